"""Training-only reward on the geodesic: progress along the shortest path to the goal on
the episode's privileged cost map (Habitat PointNav's reward), not along the straight line.

:func:`geodesic_field` computes, once per reset, the cost-to-go of every cell of the
ground-truth TTA-GEP map to the goal: a Dijkstra pass (the planners' own grid kernel,
:func:`marstta.planners.heuristics.cost_to_go`, at the map's resolution) over the map the
navigator plans on, 8-connected, a step of length ``ds`` between cells of cost ``a`` and
``b`` costing ``ds * (1 + cost_weight * (a + b) / 2)``, classical A*'s edge cost
(:class:`~marstta.planners.PlannerParams` ``cost_weight``: metres of detour one metre on
cost 1 is worth). The field is in those cost-weighted metres (a metre of cost-0 ground is
1) and prefers cheap ground, as the planners do. The map it runs on:

- the map-edge band of :func:`marstta.planners.margins.edge_band` for the env's
  ``map_margin_m`` (where an episode ends ``left_map``), and the priced clearance band of
  :func:`~marstta.planners.margins.clearance_cost` (:class:`PlanningMargins`), as the
  navigator's planning map;
- impassable ground (cost >= 1; passable costs are at most
  :data:`marstta.tta.MAX_PASSABLE_COST`) dilated by the footprint's inscribed radius
  (``PlannerParams.inscribed_radius_m``, half the rover's width): a cell whose centre
  lies closer than that to an impassable cell's centre (or to the map's border) is no
  place for the rover's centre and is left out of the graph.

Cells the pass does not reach (left out, or cut off from the goal) get the value of the
nearest reached cell plus the straight distance to it (m), so the field is finite
everywhere and the reward never becomes inf or NaN; the goal cell itself is always
reached. :meth:`GeodesicField.at` interpolates it bilinearly between cell centres.

:class:`GeodesicRewardWrapper` swaps the env's progress term for the field's: it adds
``progress_per_m * ((g - g') - (d - d'))`` to the env's reward, ``g`` the field at the
rover and ``d`` its straight distance to the goal (``info["goal_distance"]``) before and
after the step. Over an episode the reward then sums to ``progress_per_m`` times the
field's drop plus the env's other terms (time, collisions, roll-over, entrapment,
success). It reads ``env.unwrapped.ground_truth``: privileged, for training only. The
benchmark scores every agent on the env's outcome and metrics, never on this reward, and
the env's own reward is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.ndimage import distance_transform_edt, map_coordinates

from marstta.core.grid import COST, GridMap
from marstta.core.validation import non_negative, point_xy
from marstta.planners import PlannerParams
from marstta.planners.heuristics import cost_to_go
from marstta.planners.margins import PlanningMargins, clearance_cost, edge_band

#: The clearance band the field prices unless told otherwise: the navigator's.
DEFAULT_MARGINS = PlanningMargins()


@dataclass(frozen=True)
class GeodesicField:
    """Cost-to-go to the goal at each cell centre of a map.

    ``value`` (rows, cols) float64 cost-weighted metres (finite everywhere),
    ``reached`` (rows, cols) bool: the cells whose value is the Dijkstra pass's (the
    others hold the nearest reached value plus the distance to it), ``resolution`` (m)
    and ``origin`` (x, y of cell (0, 0)'s corner, m) those of the map.
    """

    value: np.ndarray
    reached: np.ndarray
    resolution: float
    origin: tuple[float, float]

    def at(self, xy: np.ndarray) -> float:
        """The field at the world point ``xy`` (2,) m, bilinear between cell centres
        (held constant beyond the outer centres)."""
        x, y = point_xy("xy", xy)
        col = (x - self.origin[0]) / self.resolution - 0.5
        row = (y - self.origin[1]) / self.resolution - 0.5
        return float(map_coordinates(self.value, [[row], [col]], order=1, mode="nearest")[0])


def planning_cost(cost: np.ndarray, resolution: float, margin_m: float, params: PlannerParams,
                  margins: PlanningMargins) -> np.ndarray:
    """``cost`` (rows, cols) as the field sees it: the edge band of ``margin_m`` (m)
    impassable and the clearance band of ``margins`` priced (both from
    :mod:`marstta.planners.margins`)."""
    cost = edge_band(cost, resolution, margin_m, params.rover)
    return clearance_cost(cost, resolution, params.rover, margins)


def geodesic_field(grid: GridMap, goal_xy: np.ndarray, margin_m: float,
                   params: PlannerParams | None = None,
                   margins: PlanningMargins = DEFAULT_MARGINS) -> GeodesicField:
    """The field (module docstring) of ``grid``'s ``cost`` layer towards ``goal_xy`` (2,)
    m; ``margin_m`` (m) the band along the map's edge that the rover's centre must keep
    out of (the env's ``map_margin_m``); ``params`` the rover, ``cost_weight`` and
    inscribed radius (None: the defaults).

    Raises ValueError when the cost has non-finite cells, or the goal is not finite, lies
    off the map, or on impassable ground (the edge band included).
    """
    if not isinstance(grid, GridMap) or COST not in grid:
        raise ValueError("grid must be a GridMap with a 'cost' layer")
    raw = np.asarray(grid[COST])
    bad = int(np.count_nonzero(~np.isfinite(raw)))
    if bad:
        raise ValueError(f"the cost layer has {bad} non-finite cells (NaN or inf)")
    goal = np.array(point_xy("goal_xy", goal_xy))
    if not grid.contains(goal):
        (x0, y0), (sx, sy) = grid.origin, grid.size_m
        raise ValueError(f"goal ({goal[0]:.4g}, {goal[1]:.4g}) is off the map x [{x0:.4g}, "
                         f"{x0 + sx:.4g}], y [{y0:.4g}, {y0 + sy:.4g}] m")
    params = PlannerParams() if params is None else params
    res = float(grid.resolution)
    cost = planning_cost(raw, res, non_negative("margin_m", margin_m), params, margins)
    row, col = grid.world_to_cell(goal)
    if cost[row, col] >= 1.0:
        raise ValueError(f"goal ({goal[0]:.4g}, {goal[1]:.4g}) lies on impassable ground "
                         f"(cost {raw[row, col]:.3g}, or within {margin_m:.3g} m of the edge)")
    dist = cost_to_go(cost, res, grid.origin, tuple(goal), cell_m=res,
                      cost_weight=params.cost_weight,
                      inscribed_radius_m=params.inscribed_radius_m).dist
    reached = np.isfinite(dist)
    gap, (rows, cols) = distance_transform_edt(~reached, return_indices=True)
    value = dist[rows, cols] + gap * res
    return GeodesicField(value, reached, res, (float(grid.origin[0]), float(grid.origin[1])))


class GeodesicRewardWrapper(gym.Wrapper):
    """Replaces the env's straight-line progress term by the decrease of the
    :func:`geodesic_field` of the episode's ground truth (module docstring); privileged,
    for training only. ``margins``: the clearance band the field prices
    (:class:`PlanningMargins`; the navigator's by default).

    ``info["geodesic_distance"]``: the field at the rover (cost-weighted m);
    ``info["geodesic_reward"]``: the term this wrapper added to the env's reward (0 on a
    step the simulation diverged, which the env pays 0). ``reset`` raises the field's
    ``ValueError`` for a goal it refuses (a given goal on impassable ground; drawn goals
    always lie on clear ground).
    """

    def __init__(self, env: gym.Env, margins: PlanningMargins = DEFAULT_MARGINS) -> None:
        super().__init__(env)
        if not isinstance(margins, PlanningMargins):
            raise ValueError(f"margins must be a PlanningMargins, got {type(margins).__name__}")
        self.margins = margins
        self.field: GeodesicField | None = None
        self._g = self._d = 0.0

    def _here(self) -> float:
        return self.field.at(self.env.unwrapped.rover_pose()[:2])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        base = self.env.unwrapped
        self.field = geodesic_field(base.ground_truth.grid, base.goal, base.map_margin_m,
                                    PlannerParams(rover=base.rover), self.margins)
        self._g, self._d = self._here(), float(info["goal_distance"])
        return obs, {**info, "geodesic_distance": self._g, "geodesic_reward": 0.0}

    def step(self, action):
        if self.field is None:
            raise RuntimeError("call reset() before step()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        if info["sim_unstable"]:  # the env pays nothing and the state is void
            return obs, reward, terminated, truncated, {**info, "geodesic_reward": 0.0,
                                                        "geodesic_distance": self._g}
        g, d = self._here(), float(info["goal_distance"])
        w = self.env.unwrapped.config.reward.progress_per_m
        added = w * ((self._g - g) - (self._d - d))
        self._g, self._d = g, d
        info = {**info, "geodesic_distance": g, "geodesic_reward": added}
        return obs, float(reward) + added, terminated, truncated, info
