"""The classical navigation stack: map -> TTA-GEP cost -> plan -> pure pursuit -> replan.

A :class:`Navigator` drives ``MarsTTA-v0`` through its own action space. At every
replan it recomputes the cost map with the rover's current pitch and roll (paper
eq 11), plans from the current pose to the goal with a planner of
:mod:`marstta.planners`, and follows the path with
:class:`marstta.nav.pursuit.PurePursuit`. It replans after
``replan_distance_m`` of driving, when it strays more than ``max_deviation_m`` from
the path, when the map changes under the path, and when progress stalls.

The map is the env's ``perception`` (:mod:`marstta.envs.perception`): the privileged
terrain (``ground_truth``) or the map the rover builds from its Navcam frames
(``navcam``, where the navigator also replans when a map update puts an impassable
cell under the path ahead).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.ndimage import binary_dilation

from marstta.core.grid import ELEVATION, LABEL
from marstta.core.validation import integer_at_least, positive
from marstta.envs.perception import PERCEPTIONS
from marstta.nav.pursuit import PurePursuit, PursuitParams
from marstta.planners import PlannerParams, plan
from marstta.tta import MAX_PASSABLE_COST, TerrainFeatures, TTAParams, gep_cost, terrain_features


def pose_from_state(state: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(x, y, yaw) and (roll, pitch) in radians from the env's ``state`` observation."""
    s = np.asarray(state, dtype=np.float64)
    yaw = math.atan2(s[5], s[6])
    return np.array([s[0], s[1], yaw]), float(s[3]), float(s[4])


@dataclass(frozen=True)
class NavigatorParams:
    """Settings of the navigation loop.

    ``planner`` a name of :func:`marstta.planners.available_planners`; ``semantic``
    True plans on the TTA-GEP cost with terrain classes, False on geometry alone.
    ``tta`` the thresholds, weights and class costs of the cost; the features come with
    the env's perceived map, and are recomputed when ``tta``'s ``window_m`` or
    ``min_valid_fraction`` differ from the map's analysis. The rover (footprint, R_mr) is
    the env's: :meth:`Navigator.reset` puts ``env.rover`` into ``planner_params`` and
    ``pursuit``. The ground under the
    rover's footprint (plus ``clear_margin_m``) at the start and at the goal is never
    impassable to the planner: the rover is already there, and the attitude check
    would otherwise lock it in.
    ``inflate_m``: impassable cells grow by this radius before planning, the usual
    configuration-space inflation for planners that treat the rover as a point
    (classical A*); None means half the rover width for ``astar`` and 0 for planners
    that check the footprint themselves (hybrid A*).
    ``reverse_fallback``: when the forward-only plan of the paper fails (a 5 m
    turning radius cannot leave a cluttered spot), plan again with reversing allowed.
    ``final_approach_m`` 3.0: closer than this to the goal the rover stops planning
    and drives the single arc through the goal (pure pursuit on the goal itself),
    forward when the goal is ahead and outside the turning circle, backward when it
    is behind and outside it, and straight back otherwise until one of the two arcs
    exists; it leaves this mode beyond twice the distance. Plans to a goal beside the
    rover, inside its 5 m turning circle, would loop around it.
    ``planner_params`` limit each search by expansions (300 000), not by time, so
    that an episode is the same on a loaded machine; the 60 s time limit is a guard.
    ``give_up_after`` consecutive failed plans end the episode for this agent.
    """

    planner: str = "hybrid_astar"
    semantic: bool = True
    tta: TTAParams = field(default_factory=TTAParams)
    planner_params: PlannerParams = field(default_factory=lambda: PlannerParams(
        max_expansions=300_000, max_time_s=60.0, goal_tolerance_m=0.4,
        goal_tolerance_yaw_deg=180.0))
    pursuit: PursuitParams = field(default_factory=PursuitParams)
    replan_distance_m: float = 3.0
    max_deviation_m: float = 1.0
    stall_time_s: float = 10.0
    stall_progress_m: float = 0.3
    clear_margin_m: float = 0.3
    inflate_m: float | None = None
    reverse_fallback: bool = True
    final_approach_m: float = 3.0
    give_up_after: int = 3

    def __post_init__(self) -> None:
        for name in ("replan_distance_m", "max_deviation_m",
                     "stall_time_s", "stall_progress_m", "clear_margin_m", "final_approach_m"):
            positive(name, getattr(self, name))
        if self.inflate_m is not None and not self.inflate_m >= 0:
            raise ValueError(f"inflate_m must be >= 0 or None, got {self.inflate_m!r}")
        integer_at_least("give_up_after", self.give_up_after, 1)


class Navigator:
    """An agent: ``reset(env, obs, info)`` once per episode, then ``act(obs, info)``."""

    def __init__(self, params: NavigatorParams | None = None,
                 perception: str = "ground_truth") -> None:
        if perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {PERCEPTIONS}, got {perception!r}")
        self.params = NavigatorParams() if params is None else params
        self.perception = perception
        self.gave_up = False
        self.path: np.ndarray | None = None

    # ---- episode ------------------------------------------------------------------
    def reset(self, env: Any, obs: dict, info: dict) -> None:
        base = env.unwrapped
        if base.config.perception != self.perception:
            raise ValueError(f"a {self.perception!r} agent needs the env's perception to be "
                             f"{self.perception!r}, got {base.config.perception!r}")
        self._map = base.perception
        self._map_version = self._map.version
        self._goal = np.asarray(base.goal, dtype=np.float64)
        self._dt = float(base.config.control_dt_s)
        self._env = base
        self._rover = base.rover
        self._planner_params = replace(self.params.planner_params, rover=base.rover)
        self._pursuit_params = replace(self.params.pursuit, rover=base.rover)
        self.gave_up = False
        self.path = None
        self._approach = False
        self._static_version = -1
        self._features_version = -1
        self._pursuit: PurePursuit | None = None
        self._failures = 0
        self.planning_time_s = 0.0
        self.replans = 0
        self._plan(obs)

    def act(self, obs: dict, info: dict) -> np.ndarray:
        """The action for this control step (zeros while there is no path)."""
        pose, _, _ = pose_from_state(obs["state"])
        self._track.append(pose[:2].copy())
        dist = float(np.hypot(*(self._goal - pose[:2])))
        self._approach = (dist < self.params.final_approach_m * (2.0 if self._approach else 1.0)
                          and self._clear_to_goal(pose[:2]))
        if self._approach:
            return self._approach_command(pose)
        if self._needs_replan(pose):
            self._plan(obs)
        if self._pursuit is None:
            return np.zeros(2, np.float32)
        return self._pursuit.command(pose)

    def stats(self) -> dict[str, float]:
        return {"planning_time_s": self.planning_time_s, "replans": self.replans}

    def _features(self) -> TerrainFeatures:
        """The terrain features of the current map with this navigator's ``tta`` window and
        valid fraction: the map's own when they agree, else recomputed (cached per map
        version)."""
        m, tta = self._map, self.params.tta
        if (tta.window_cells(m.grid.resolution) == m.features.window
                and tta.min_valid_fraction == m.params.min_valid_fraction):
            return m.features
        if self._features_version != m.version:
            self._own_features = terrain_features(m.grid[ELEVATION], m.grid.resolution,
                                                  params=tta)
            self._features_version = m.version
        return self._own_features

    def _zero_attitude_cost(self) -> np.ndarray:
        """The cost of the current map without the attitude check, cached per map version."""
        m = self._map
        if self._static_version != m.version:
            self._static_cost = gep_cost(self._features(), self._labels(), self.params.tta)
            self._static_version = m.version
        return self._static_cost

    def _labels(self) -> np.ndarray | None:
        """The map's labels when the cost is semantic and the map has labels, else None."""
        grid = self._map.grid
        return grid[LABEL] if self.params.semantic and LABEL in grid else None

    def _clear_to_goal(self, xy: np.ndarray) -> bool:
        """True when a rover-wide band from ``xy`` to the goal crosses no impassable cell."""
        d = self._goal - xy
        n = max(2, int(np.hypot(*d) / self._map.grid.resolution) + 1)
        side = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
        half = self._rover.width_m / 2
        pts = np.concatenate([xy + np.linspace(0, 1, n)[:, None] * d + o * side
                              for o in (-half, 0.0, half)])
        return not self._any_impassable(pts, outside_blocks=True)

    def _approach_command(self, pose: np.ndarray) -> np.ndarray:
        """The last metres: the arc through the goal, forward or backward (see params)."""
        pp, rover = self._pursuit_params, self._rover
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = self._goal - pose[:2]
        x, y = c * dx + s * dy, -s * dx + c * dy  # goal in the rover frame
        d2 = x * x + y * y
        reachable = d2 >= 2.0 * rover.min_turn_radius_m * abs(y)  # arc radius >= R_mr
        if reachable and x != 0.0:
            direction = 1.0 if x > 0.0 else -1.0
            # the arc through the goal has curvature 2 y / d^2 in the rover frame; driven
            # backward the same steering angle traces the same arc
            steer = rover.steer_angle(2.0 * y / d2) / rover.max_steer_rad
            return np.array([direction * pp.min_speed, np.clip(steer, -1.0, 1.0)], np.float32)
        return np.array([-pp.min_speed, 0.0], np.float32)  # back off until an arc exists

    # ---- planning -----------------------------------------------------------------
    @property
    def inflation_m(self) -> float:
        p = self.params
        if p.inflate_m is not None:
            return p.inflate_m
        return self._rover.width_m / 2 if p.planner == "astar" else 0.0

    def cost_map(self, roll: float, pitch: float) -> np.ndarray:
        """TTA-GEP cost of the planning grid at the current attitude (eq 11), inflated."""
        p = self.params
        cost = gep_cost(self._features(), self._labels(), p.tta,
                        attitude=(math.degrees(pitch), math.degrees(roll)))
        r = int(round(self.inflation_m / self._map.grid.resolution))
        if r > 0:
            yy, xx = np.ogrid[-r:r + 1, -r:r + 1]
            grown = binary_dilation(cost >= 1.0, structure=xx * xx + yy * yy <= r * r)
            cost[grown] = 1.0
        return cost

    def _clear_disk(self, cost: np.ndarray, xy: np.ndarray) -> None:
        m = self._map
        rows, cols = cost.shape
        radius = self._planner_params.footprint_radius_m + self.params.clear_margin_m
        r = int(math.ceil(radius / m.grid.resolution))
        r0, c0 = (int(v) for v in m.grid.world_to_cell(xy))
        rs = slice(max(0, r0 - r), min(rows, r0 + r + 1))
        cs = slice(max(0, c0 - r), min(cols, c0 + r + 1))
        rr, cc = np.ogrid[rs, cs]
        block = cost[rs, cs]  # a view: edited in place
        disk = ((rr - r0) ** 2 + (cc - c0) ** 2 <= r * r) & (block >= 1.0)
        block[disk] = MAX_PASSABLE_COST

    def _plan(self, obs: dict) -> None:
        p = self.params
        pose, roll, pitch = pose_from_state(obs["state"])
        cost = self.cost_map(roll, pitch)
        self._clear_disk(cost, pose[:2])
        self._clear_disk(cost, self._goal)
        t0 = time.perf_counter()
        attempts = [self._planner_params]
        if p.reverse_fallback and not self._planner_params.allow_reverse:
            attempts.append(replace(self._planner_params, allow_reverse=True))
        poses = np.zeros((0, 3))
        for params in attempts:
            try:
                result = plan(cost, pose, self._goal, resolution=self._map.grid.resolution,
                              origin=self._map.grid.origin, planner=p.planner, params=params)
            except ValueError:  # e.g. the rover was pushed off the map edge
                break
            if result.status in ("ok", "timeout") and len(result.poses) >= 2:
                poses = result.poses
                break
        self.planning_time_s += time.perf_counter() - t0
        self.replans += 1
        if len(poses) >= 2:
            self.path = poses
            self._pursuit = PurePursuit(poses, self._pursuit_params)
            self._failures = 0
            self._env.set_planned_path(poses[:, :2])
        else:
            self._failures += 1
            self.gave_up = self._failures >= p.give_up_after
            self._pursuit = None
        self._plan_xy = pose[:2].copy()
        self._track: deque[np.ndarray] = deque([pose[:2].copy()],
                                               maxlen=int(math.ceil(p.stall_time_s / self._dt)) + 1)

    def _blocked_ahead(self, xy: np.ndarray) -> bool:
        """True when the path still ahead crosses a cell the current map forbids."""
        ahead = self.path[:, :2][np.hypot(*(self.path[:, :2] - xy).T).argmin():]
        return self._any_impassable(ahead, outside_blocks=False)

    def _any_impassable(self, xy: np.ndarray, outside_blocks: bool) -> bool:
        """True when a world point of ``xy`` (N, 2) is on an impassable cell of the current
        map (at zero attitude), or off the map when ``outside_blocks``."""
        m = self._map
        cost = self._zero_attitude_cost()
        row, col = m.grid.world_to_cell(xy).T
        inside = (row >= 0) & (row < cost.shape[0]) & (col >= 0) & (col < cost.shape[1])
        if outside_blocks and not inside.all():
            return True
        return bool((cost[row[inside], col[inside]] >= 1.0).any())

    def _needs_replan(self, pose: np.ndarray) -> bool:
        p = self.params
        xy = pose[:2]
        if self._pursuit is None:
            return True
        if np.hypot(*(xy - self._plan_xy)) >= p.replan_distance_m:
            return True
        if self._pursuit.cross_track_m(xy) > p.max_deviation_m:
            return True
        if self._map.version != self._map_version:  # a new map: is the way ahead still open?
            self._map_version = self._map.version
            if self._blocked_ahead(xy):
                return True
        # stalled: less than stall_progress_m over the last stall_time_s
        full = len(self._track) == self._track.maxlen
        return full and float(np.hypot(*(xy - self._track[0]))) < p.stall_progress_m
