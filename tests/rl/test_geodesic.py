"""The geodesic training reward: its field against a brute-force shortest path, its
lookup, its bad input, and the wrapper's reward over an episode."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from marstta.core.classes import TerrainClass
from marstta.core.grid import COST, GridMap
from marstta.core.rover import RoverSpec
from marstta.envs import Terrain
from marstta.planners import PlannerParams
from marstta.planners.margins import PlanningMargins
from marstta.rl.geodesic import GeodesicRewardWrapper, geodesic_field, planning_cost

RES = 0.1
#: A narrow rover (inscribed radius 0.15 m: obstacles grow by one cell ring at 0.1 m)
#: and an edge margin of one cell of band, so that small maps keep room to drive.
PARAMS = PlannerParams(rover=RoverSpec(track_m=0.3), cost_weight=2.0)
MARGIN_M = 0.2


def _brute_force(cost: np.ndarray, goal: tuple[int, int], params: PlannerParams
                 ) -> np.ndarray:
    """Bellman-Ford over the 8-connected graph of the cells whose centre lies at least the
    inscribed radius from every impassable cell's centre and from the ring of cells
    around the map; a step costs its length times the mean of ``1 + w c`` of its ends."""
    rows, cols = cost.shape
    walls = [(r, c) for r in range(-1, rows + 1) for c in range(-1, cols + 1)
             if not (0 <= r < rows and 0 <= c < cols) or cost[r, c] >= 1.0]
    radius = params.inscribed_radius_m
    free = np.array([[cost[r, c] < 1.0 and all(RES * math.hypot(r - a, c - b) >= radius - 1e-9
                                                for a, b in walls)
                      for c in range(cols)] for r in range(rows)])
    per_m = 1.0 + params.cost_weight * cost.astype(np.float64)
    dist = np.full(cost.shape, np.inf)
    dist[goal] = 0.0
    changed = True
    while changed:
        changed = False
        for r in range(rows):
            for c in range(cols):
                if not np.isfinite(dist[r, c]):
                    continue
                for dr in (-1, 0, 1):
                    for dc in (-1, 0, 1):
                        a, b = r + dr, c + dc
                        if (dr, dc) == (0, 0) or not (0 <= a < rows and 0 <= b < cols) \
                                or not free[a, b]:
                            continue
                        step = RES * math.hypot(dr, dc) * (per_m[r, c] + per_m[a, b]) / 2
                        if dist[r, c] + step < dist[a, b] - 1e-12:
                            dist[a, b] = dist[r, c] + step
                            changed = True
    return dist


def _map() -> np.ndarray:
    """14 x 18 cells: costs of a noisy field, a wall with a gap, and a walled-in pocket
    that no path reaches."""
    rng = np.random.default_rng(3)
    cost = rng.uniform(0.0, 0.8, (14, 18)).astype(np.float32)
    cost[:9, 8] = 1.0  # a wall from the bottom edge, open above row 9
    cost[9:13, 12:17] = 1.0  # a block ...
    cost[10:12, 13:16] = 0.1  # ... with a hollow no rover fits in or reaches
    cost[3:6, 2:4] = 1.0  # a rock near the goal
    return cost


def test_field_equals_a_brute_force_shortest_path():
    cost = _map()
    grid = GridMap.from_layers(RES, (2.0, -1.0), **{COST: cost})
    goal_rc = (4, 5)
    goal_xy = grid.cell_to_world(np.array(goal_rc))
    field = geodesic_field(grid, goal_xy, MARGIN_M, PARAMS)
    expected = _brute_force(planning_cost(cost, RES, MARGIN_M, PARAMS, PlanningMargins()),
                            goal_rc, PARAMS)
    reached = np.isfinite(expected)
    np.testing.assert_array_equal(field.reached, reached)
    np.testing.assert_allclose(field.value[reached], expected[reached], rtol=1e-12, atol=1e-12)
    assert field.value[goal_rc] == 0.0
    # the far side of the wall is reached round its end, not through it
    assert field.value[2, 12] > RES * math.hypot(2 - 4, 12 - 5) * 3.0
    # unreached cells (the hollow, the band beside walls and the edge) hold the nearest
    # reached value plus the distance to it
    assert not reached[11, 14] and not reached[0, 0]
    rr, cc = np.nonzero(reached)
    for r, c in zip(*np.nonzero(~reached), strict=True):
        gap = np.hypot(rr - r, cc - c)
        nearest = gap == gap.min()
        assert np.isclose(field.value[r, c], expected[rr, cc][nearest] + RES * gap.min()).any()
    assert np.isfinite(field.value).all()


def test_uniform_ground_is_length_times_one_plus_weighted_cost():
    grid = GridMap.from_layers(RES, (0.0, 0.0), **{COST: np.full((9, 30), 0.25, np.float32)})
    field = geodesic_field(grid, grid.cell_to_world(np.array([4, 3])), 0.0, PARAMS,
                           PlanningMargins(clearance_cost=0.0, decay_cost=0.0))
    per_m = 1.0 + PARAMS.cost_weight * 0.25
    np.testing.assert_allclose(field.value[4, 3:27], RES * np.arange(24) * per_m, rtol=1e-6)


def test_lookup_is_bilinear_between_cell_centres():
    grid = GridMap.from_layers(RES, (1.0, 1.0), **{COST: np.zeros((12, 12), np.float32)})
    field = geodesic_field(grid, (1.55, 1.55), 0.0, PARAMS)
    centre = grid.cell_to_world(np.array([6, 7]))
    assert field.at(centre) == pytest.approx(field.value[6, 7])
    mid = grid.cell_to_world(np.array([6, 7])) + [RES / 2, 0.0]
    assert field.at(mid) == pytest.approx(field.value[6, 7:9].mean())
    assert field.at((-50.0, 1.0)) == pytest.approx(field.value[0, 0])  # clamped off the map


def test_bad_input_is_refused():
    cost = _map()
    grid = GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost})
    with pytest.raises(ValueError, match="off the map"):
        geodesic_field(grid, (5.0, 0.5), MARGIN_M, PARAMS)
    with pytest.raises(ValueError, match="impassable"):
        geodesic_field(grid, (0.85, 0.45), MARGIN_M, PARAMS)  # on the wall
    with pytest.raises(ValueError, match="impassable"):
        geodesic_field(grid, (0.05, 0.7), MARGIN_M, PARAMS)  # in the edge band
    with pytest.raises(ValueError, match="finite"):
        geodesic_field(grid, (np.nan, 0.5), MARGIN_M, PARAMS)
    nan = cost.copy()
    nan[7, 7] = np.nan
    with pytest.raises(ValueError, match="1 non-finite"):
        geodesic_field(GridMap.from_layers(RES, (0.0, 0.0), **{COST: nan}), (0.55, 0.45),
                       MARGIN_M, PARAMS)
    with pytest.raises(ValueError, match="margin_m"):
        geodesic_field(grid, (0.55, 0.45), -1.0, PARAMS)


def _sand_wall() -> Terrain:
    """16 m of flat soil with a sand strip across x 7-9 m, open above y 11 m."""
    labels = np.full((64, 64), TerrainClass.SOIL, np.uint8)
    labels[:44, 28:36] = TerrainClass.SAND
    return Terrain(height=np.zeros((64, 64), np.float32), labels=labels, resolution=0.25)


def test_episode_reward_sums_to_the_field_drop_plus_the_other_terms():
    env = GeodesicRewardWrapper(gym.make("MarsTTA-v0", max_episode_steps=40))
    options = {"terrain": _sand_wall(), "start": (4.0, 6.0, 0.0), "goal": (12.0, 6.0)}
    _, info = env.reset(seed=0, options=options)
    base = env.unwrapped
    g0, d0 = env.field.at(base.rover_pose()[:2]), info["goal_distance"]
    assert info["geodesic_distance"] == g0
    assert g0 > d0 + 3.0  # round the sand, not through it
    total, env_total, steps = 0.0, 0.0, 0
    done = False
    while not done:
        _, r, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        total += r
        env_total += r - info["geodesic_reward"]
        steps += 1
        done = terminated or truncated
    cfg = base.config
    assert steps == 40 and info["collisions"] == 0 and not info["entrapped"]
    g_end = env.field.at(base.rover_pose()[:2])
    assert info["geodesic_distance"] == g_end
    time_terms = -cfg.reward.time_per_s * cfg.control_dt_s * steps
    w = cfg.reward.progress_per_m
    assert total == pytest.approx(w * (g0 - g_end) + time_terms, abs=1e-9)
    # the env's own reward is the straight line's drop plus the same terms
    assert env_total == pytest.approx(w * (d0 - info["goal_distance"]) + time_terms, abs=1e-9)
    assert env_total - total > 0.5  # heading into the sand pays less
    env.close()
