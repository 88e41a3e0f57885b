"""Task sampling: distance, clearance, a connected corridor, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.core.classes import TerrainClass
from marstta.core.grid import COST, LABEL, GridMap
from marstta.envs.tasks import TaskSampler

RES = 0.1


def wall_map() -> GridMap:
    """20 m square, free but for a wall across x = 10 m with no gap."""
    cost = np.zeros((200, 200), np.float32)
    cost[:, 98:102] = 1.0
    return GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost})


def test_tasks_keep_their_distance_clearance_and_side_of_the_wall():
    sampler = TaskSampler(wall_map(), clearance_m=1.0, corridor_clearance_m=0.6)
    rng = np.random.default_rng(0)
    for _ in range(50):
        task = sampler.sample(rng, (4.0, 6.0), edge_margin_m=1.5)
        start, goal = task.start, task.goal
        assert 4.0 <= np.hypot(*(goal - start[:2])) <= 6.0
        for xy in (start[:2], goal):
            assert 1.5 <= xy[0] <= 18.5 and 1.5 <= xy[1] <= 18.5
            assert abs(xy[0] - 10.0) >= 1.2  # wall half width 0.2 + clearance 1.0
        assert (start[0] < 10.0) == (goal[0] < 10.0)  # the wall has no gap
        bearing = np.arctan2(*(goal - start[:2])[::-1])
        assert abs(np.angle(np.exp(1j * (start[2] - bearing)))) <= np.pi / 4 + 1e-9


def test_the_same_seed_draws_the_same_task():
    sampler = TaskSampler(wall_map(), 1.0, 0.6)
    a = sampler.sample(np.random.default_rng(7), (4.0, 6.0), 1.5)
    b = sampler.sample(np.random.default_rng(7), (4.0, 6.0), 1.5)
    np.testing.assert_array_equal(a.start, b.start)
    np.testing.assert_array_equal(a.goal, b.goal)


def test_impossible_tasks_raise():
    sampler = TaskSampler(wall_map(), 1.0, 0.6)
    with pytest.raises(ValueError, match="requested distance"):
        sampler.sample(np.random.default_rng(0), (30.0, 40.0), 1.5)
    blocked = GridMap.from_layers(RES, (0.0, 0.0), **{COST: np.ones((50, 50), np.float32)})
    with pytest.raises(ValueError, match="no passable ground"):
        TaskSampler(blocked, 1.0, 0.6).sample(np.random.default_rng(0), (1.0, 2.0), 0.5)
    with pytest.raises(ValueError, match="clearance_m"):
        TaskSampler(blocked, -1.0, 0.6)


def sand_band_map() -> GridMap:
    """40 m square of soil with a sand band (impassable to GEP) at 18-22 m x, 5-35 m y."""
    cost = np.zeros((400, 400), np.float32)
    labels = np.full((400, 400), TerrainClass.SOIL, np.uint8)
    labels[50:350, 180:220] = TerrainClass.SAND
    cost[50:350, 180:220] = 1.0
    return GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost, LABEL: labels})


def sand_along(labels: np.ndarray, res: float, start: np.ndarray, goal: np.ndarray) -> float:
    """Metres of sand on the segment, counted on 1 cm steps (independent of the sampler)."""
    n = int(np.hypot(*(goal - start)) / 0.01) + 1
    pts = start + np.linspace(0.0, 1.0, n)[:, None] * (goal - start)
    rc = np.floor(pts[:, ::-1] / res).astype(int)
    return float((labels[rc[:, 0], rc[:, 1]] == TerrainClass.SAND).sum() * 0.01)


def test_crossing_tasks_cross_the_sand_and_pass_the_feasibility_check():
    grid = sand_band_map()
    sampler = TaskSampler(grid, clearance_m=1.0, corridor_clearance_m=0.6)
    seen = []

    def feasible(start, goal):
        seen.append((start.copy(), goal.copy()))
        return len(seen) % 2 == 0  # every other candidate is refused

    rng = np.random.default_rng(1)
    for _ in range(10):
        task = sampler.sample(rng, (15.0, 30.0), 2.0, "crossing", 2.0, feasible=feasible)
        assert task.family == "crossing"
        assert 15.0 <= np.hypot(*(task.goal - task.start[:2])) <= 30.0
        sand = sand_along(grid[LABEL], RES, task.start[:2], task.goal)
        assert sand >= 2.0 and abs(sand - task.sand_m) < 0.1
        np.testing.assert_array_equal(seen[-1][1], task.goal)  # the last check admitted it
    assert len(seen) == 20


def test_crossing_falls_back_to_impassable_ground_and_gives_up_clearly():
    cost = np.zeros((400, 400), np.float32)
    cost[150:250, 195:205] = 1.0  # a rock field, no sand anywhere
    grid = GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost})
    sampler = TaskSampler(grid, 1.0, 0.6)
    task = sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "crossing")
    assert task.sand_m == 0.0 and task.blocked_m > 0.0
    with pytest.raises(ValueError, match="feasibility"):
        sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "crossing",
                       feasible=lambda s, g: False)
    with pytest.raises(ValueError, match="family"):
        sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "scenic")


def test_the_env_draws_crossing_tasks_over_the_terrain_sand():
    from marstta.envs.mars_env import MarsTTAEnv

    env = MarsTTAEnv(difficulty="sand_field", task_family="crossing")
    try:
        sand = []
        for seed in range(4):
            obs, _ = env.reset(seed=seed)
            task, t = env.task, env.terrain
            assert task.family == "crossing"
            assert 15.0 <= float(obs["goal"][2]) <= 30.5  # the rover settled near the start
            # independent of the sampler: the true labels at the terrain's own resolution
            o = np.asarray(t.origin)
            sand.append(sand_along(t.labels, t.resolution, task.start[:2] - o, task.goal - o))
        assert sum(s >= 2.0 for s in sand) >= 3, sand
    finally:
        env.close()
    with pytest.raises(ValueError, match="task_family"):
        MarsTTAEnv(task_family="scenic")


def test_a_terrain_without_a_task_is_redrawn_a_few_times_then_the_reset_fails():
    from marstta.envs.mars_env import MAX_TERRAIN_DRAWS, MarsTTAEnv

    env = MarsTTAEnv(terrain_size_m=12.0, task_family="crossing",
                     crossing_distance_m=(20.0, 25.0))  # longer than the map allows
    generated = []
    make = env._generate_terrain
    env._generate_terrain = lambda options: generated.append(1) or make(options)
    try:
        with pytest.raises(ValueError, match="crossing"):
            env.reset(seed=0)
        assert len(generated) == MAX_TERRAIN_DRAWS
        generated.clear()
        with pytest.raises(ValueError, match="crossing"):  # a given terrain is kept
            env.reset(seed=0, options={"terrain": env.terrain})
        assert not generated
    finally:
        env.close()
