"""The classical navigation stack: map -> TTA-GEP cost -> plan -> pure pursuit -> replan.

A :class:`Navigator` drives ``MarsTTA-v0`` through its own action space. At every
replan it computes the cost map, with the rover's current pitch and roll (paper eq 11)
applied around the rover, plans from the current pose to the goal with a planner of
:mod:`marstta.planners`, and follows the path with
:class:`marstta.nav.pursuit.PurePursuit`.

It asks for a new plan (the *reason*, recorded with every replan in :meth:`stats`):

============  ==========================================================================
reason        when
============  ==========================================================================
start         at reset
distance      after ``replan_distance_m`` of driving; the current plan is kept unless
              the new one is ``keep_margin`` cheaper (the new map or attitude may
              show a better way, but a valid plan is not swapped for an equal one)
map_update    the Navcam map changed (kept likewise while the path ahead stays open)
blocked       the map update put an impassable cell on the path ahead
deviation     the rover strayed more than ``max_deviation_m`` from the path
stall         over ``stall_time_s``, the progress *along the path* was under
              ``stall_fraction`` of the distance the speed commands asked for (a
              planned shunt to and fro is progress; slipping in place is not); the
              rover first backs out (recovery, below)
finished      the path ended short of the goal
retry         a failed plan is tried again after ``retry_after_s`` (or a new map)
recovery      after backing out ``backout_m`` along the driven track
approach      the final approach (below) stalled or lost its way
============  ==========================================================================

Each plan tries planner *modes* in turn, and the record says which one answered:
``forward`` (the paper's forward-only hybrid A*) and ``reverse`` (reverse legs with the
planner's gear-change cost): the mode of the last adopted plan first (forward at the
start), the other when the first fails or its path is over ``detour_ratio`` times the
distance to the goal, the cheaper of the two kept; when both fail, ``tight``: reverse
legs and the rover's full steering lock, without the steering reserve and on the cost
of zero attitude (a rover boxed in by the reserve's wider arcs, or by the eq 11 limit of
a roll it has on a side slope, which moving on will change); in recovery, ``widened``
(``widen_factor`` times the expansions, reverse legs allowed). With ``reverse`` off (the
paper's method, agent ``hybrid_gep_fwd``) the rover never drives backward.

The Navcam looks forward, so the rover backs only over ground it has mapped: on a
Navcam map, cells without elevation (never seen) are impassable to reverse legs
(:func:`marstta.planners.plan`'s ``reverse_cost``), except within ``blind_radius_m`` of
the rover (the ground its own deck hides from the mast), and a straight back-out must
cross mapped ground there too. No back-out ends closer to the map edge
than the env's ``map_margin_m``.

Recovery is bounded: a failed plan or a stall backs the rover out along its driven
track (at most ``max_backouts`` times per episode) and replans with the widened
search; with no back-out left, a failed plan is retried every ``retry_after_s``, and
``give_up_after`` consecutive such failures end the episode (``no_path``).

The map is the env's ``perception`` (:mod:`marstta.envs.perception`): the privileged
terrain (``ground_truth``) or the map the rover builds from its Navcam frames
(``navcam``).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from scipy.ndimage import binary_dilation

from marstta.core.grid import ELEVATION, LABEL
from marstta.core.validation import integer_at_least, positive, unit_interval
from marstta.envs.perception import PERCEPTIONS
from marstta.nav.pursuit import PurePursuit, PursuitParams, split_at_cusps
from marstta.planners import PlannerParams, plan
from marstta.planners.margins import PlanningMargins, clearance_cost, edge_band
from marstta.planners.metrics import path_cost, path_length
from marstta.tta import MAX_PASSABLE_COST, TerrainFeatures, TTAParams, gep_cost, terrain_features

#: Reasons for a replan (see the module docstring), in the order of the table.
REASONS = ("start", "distance", "map_update", "blocked", "deviation", "stall", "finished",
           "retry", "recovery", "approach")
#: Planner modes a plan can come from.
MODES = ("forward", "reverse", "tight", "widened")
#: Results of a record entry that was a plan (the others: "backout", "approach").
PLAN_RESULTS = ("new", "kept", "failed")
#: Spacing (m) of the poses of a back-out path.
_BACKOUT_SPACING_M = 0.1


def pose_from_state(state: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(x, y, yaw) and (roll, pitch) in radians from the env's ``state`` observation."""
    s = np.asarray(state, dtype=np.float64)
    yaw = math.atan2(s[5], s[6])
    return np.array([s[0], s[1], yaw]), float(s[3]), float(s[4])


@dataclass(frozen=True)
class NavigatorParams:
    """Settings of the navigation loop (reasons, modes and recovery: module docstring).

    ``planner`` a name of :func:`marstta.planners.available_planners`; ``semantic``
    True plans on the TTA-GEP cost with terrain classes, False on geometry alone.
    ``tta`` the thresholds, weights and class costs of the cost; the features come with
    the env's perceived map, and are recomputed when ``tta``'s ``window_m`` or
    ``min_valid_fraction`` differ from the map's analysis. The rover (footprint, R_mr) is
    the env's: :meth:`Navigator.reset` puts ``env.rover`` into ``planner_params`` and
    ``pursuit``.
    ``attitude_radius_m`` 3.0: the eq 11 limit (the slope a cell may have at the
    rover's current pitch and roll) applies within this distance of the rover, where
    that attitude holds; beyond it the cost is that of zero attitude. The ground under
    the rover's footprint (plus ``clear_margin_m``) at the start and at the goal is never
    impassable to the planner: the rover is already there.
    ``inflate_m``: impassable cells grow by this radius before planning, the usual
    configuration-space inflation for planners that treat the rover as a point
    (classical A*); None means half the rover width for ``astar`` and 0 for planners
    that check the footprint themselves (hybrid A*).
    ``margins`` (:class:`marstta.planners.margins.PlanningMargins`): the clearance band
    beside impassable ground and its decaying cost, so that paths keep a margin for the
    follower's tracking error where there is room (a footprint that only just clears
    sand puts a wheel in it), and the steering reserve: plans curve at most
    ``1 - steer_reserve`` of the rover's largest curvature, so that the follower keeps
    steering in hand on the tightest arcs (a plan at full lock leaves none, and the
    rover, which understeers on loose ground, drifts to the outside of the turn). Not
    part of the paper's method: ``hybrid_gep_fwd`` plans without either, at R_mr.
    ``final_approach_m`` 3.0: closer than this to the goal, with a rover-wide band to the
    goal free of impassable cells and the goal outside the turning circles, the rover
    stops planning and drives the single arc through the goal (forward when the goal is
    ahead, backward when behind and ``reverse``). Hysteresis: it stays in this mode
    within twice the distance while the centre line to the goal is free, so that a band
    grazing one impassable cell does not toggle it. A goal inside a turning circle is
    left to the plan (with reverse legs, a turn in a few moves).
    ``blind_radius_m`` 2.0: the mast cannot see the ground this close to the rover (its
    lowest ray meets the ground about 1.5 m from the mast; the deck hides the ground
    behind to about 1.7 m from the centre), so reverse legs may cross unseen ground
    within it; farther out they keep to ground the Navcam has mapped.
    ``planner_params`` limit each search by expansions (300 000), not by time, so
    that an episode is the same on a loaded machine; the 60 s time limit is a guard.
    """

    planner: str = "hybrid_astar"
    semantic: bool = True
    reverse: bool = True
    tta: TTAParams = field(default_factory=TTAParams)
    planner_params: PlannerParams = field(default_factory=lambda: PlannerParams(
        max_expansions=300_000, max_time_s=60.0, goal_tolerance_m=0.4,
        goal_tolerance_yaw_deg=180.0))
    pursuit: PursuitParams = field(default_factory=PursuitParams)
    replan_distance_m: float = 3.0
    keep_margin: float = 0.1
    detour_ratio: float = 2.0
    max_deviation_m: float = 1.0
    stall_time_s: float = 10.0
    stall_fraction: float = 0.25
    attitude_radius_m: float = 3.0
    clear_margin_m: float = 0.3
    inflate_m: float | None = None
    margins: PlanningMargins = field(default_factory=PlanningMargins)
    blind_radius_m: float = 2.0
    final_approach_m: float = 3.0
    backout_m: float = 2.0
    max_backouts: int = 3
    widen_factor: int = 4
    retry_after_s: float = 2.0
    give_up_after: int = 3

    def __post_init__(self) -> None:
        for name in ("replan_distance_m", "max_deviation_m", "stall_time_s",
                     "attitude_radius_m", "clear_margin_m", "blind_radius_m",
                     "final_approach_m", "backout_m", "retry_after_s"):
            positive(name, getattr(self, name))
        unit_interval("keep_margin", self.keep_margin)
        unit_interval("stall_fraction", self.stall_fraction)
        if not isinstance(self.margins, PlanningMargins):
            raise ValueError(f"margins must be a PlanningMargins, got {self.margins!r}")
        if not positive("detour_ratio", self.detour_ratio) >= 1.0:
            raise ValueError(f"detour_ratio must be >= 1, got {self.detour_ratio}")
        if self.inflate_m is not None and not self.inflate_m >= 0:
            raise ValueError(f"inflate_m must be >= 0 or None, got {self.inflate_m!r}")
        if not isinstance(self.reverse, bool):
            raise ValueError(f"reverse must be a bool, got {self.reverse!r}")
        integer_at_least("max_backouts", self.max_backouts, 0)
        integer_at_least("widen_factor", self.widen_factor, 1)
        integer_at_least("give_up_after", self.give_up_after, 1)


@dataclass
class Replan:
    """One entry of the replan record: control ``step``, ``reason`` (:data:`REASONS`),
    ``result`` ("new": the plan was adopted, "kept": the current plan stayed, "failed",
    "backout": a recovery began), the ``mode`` that answered (:data:`MODES`, "" when none),
    the adopted path's ``length_m`` and ``cusps``, the searches' ``expansions`` and
    wall ``time_s``, and the ``message`` of a failure."""

    step: int
    reason: str
    result: str
    mode: str = ""
    length_m: float = 0.0
    cusps: int = 0
    expansions: int = 0
    time_s: float = 0.0
    message: str = ""


class ProgressMonitor:
    """Stall detector over a window of ``steps`` control steps: stalled when the best
    progress so far (metres, larger is better) grew by less than ``fraction`` of the
    distance commanded over the window (metres the speed commands asked for)."""

    def __init__(self, steps: int, fraction: float) -> None:
        self._best: deque[float] = deque(maxlen=steps + 1)
        self._asked: deque[float] = deque(maxlen=steps + 1)
        self._fraction = fraction

    def reset(self) -> None:
        self._best.clear()
        self._asked.clear()

    def stalled(self, progress: float, commanded_m: float) -> bool:
        """Record one step (``progress`` so far, ``commanded_m`` asked for in the step)."""
        best = max(progress, self._best[-1]) if self._best else progress
        self._best.append(best)
        self._asked.append((self._asked[-1] if self._asked else 0.0) + abs(commanded_m))
        if len(self._best) < self._best.maxlen:
            return False
        asked = self._asked[-1] - self._asked[0]
        return asked > 0.0 and self._best[-1] - self._best[0] < self._fraction * asked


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
        p = self.params
        self._map = base.perception
        self._map_version = self._map.version
        self._goal = np.asarray(base.goal, dtype=np.float64)
        self._dt = float(base.config.control_dt_s)
        self._env = base
        self._rover = base.rover
        self._map_margin_m = float(base.map_margin_m)
        # plan tighter than the rover can steer, so that the follower has steering left
        # to correct its tracking error on the tightest planned arcs
        self._planner_params = replace(p.planner_params,
                                       rover=p.margins.planning_rover(base.rover))
        self._pursuit_params = replace(p.pursuit, rover=base.rover)
        self.gave_up = False
        self.path = None
        #: distance (m) from the rover to the path it follows after the last action
        self.cross_track_m: float | None = None
        self.events: list[Replan] = []
        self.planning_time_s = 0.0
        self._step = 0
        self._mode = "follow"  # or "approach", "backout", "wait"
        self._static_version = -1
        self._features_version = -1
        self._pursuit: PurePursuit | None = None
        self._failures = 0
        self._backouts = 0
        self._wait_until = 0
        self._approach_after = 0
        self._pending: str | None = None
        self._last_mode = "forward"
        window = int(math.ceil(p.stall_time_s / self._dt))
        self._monitor = ProgressMonitor(window, p.stall_fraction)
        self._asked_m = 0.0  # the distance the last action asked for
        self._track: deque[np.ndarray] = deque(maxlen=int(60.0 / self._dt))
        pose, _, _ = pose_from_state(obs["state"])
        self._track.append(pose)
        self._replan(obs, "start")

    def act(self, obs: dict, info: dict) -> np.ndarray:
        """The action for this control step (zeros while there is no path)."""
        self._step += 1
        pose, _, _ = pose_from_state(obs["state"])
        self._track.append(pose)
        action = self._act(obs, pose)
        self._asked_m = float(action[0]) * self._rover.max_speed_mps * self._dt
        self.cross_track_m = (None if self._pursuit is None
                              else self._pursuit.cross_track_m(pose[:2]))
        return action

    def _act(self, obs: dict, pose: np.ndarray) -> np.ndarray:
        if self._mode in ("follow", "approach"):
            action = self._approach(pose)
            if action is not None:
                return action
        reason = self._replan_reason(pose[:2])
        if reason == "stall" and self._start_backout(reason):
            reason = None  # back out first, then plan (reason "recovery")
        if reason is not None:
            self._replan(obs, reason)
        if self._pursuit is None:
            return np.zeros(2, np.float32)
        return self._pursuit.command(pose)

    def stats(self) -> dict[str, Any]:
        """Planning time (s), the number of replans, and the replan record (a list of
        :class:`Replan` as dicts) of the episode."""
        return {"planning_time_s": self.planning_time_s,
                "replans": sum(e.result in PLAN_RESULTS for e in self.events),
                "events": [asdict(e) for e in self.events]}

    # ---- when to plan ---------------------------------------------------------------
    def _replan_reason(self, xy: np.ndarray) -> str | None:
        """Why to plan now, or None (the stall monitor advances one step)."""
        p = self.params
        if self._pending is not None:
            reason, self._pending = self._pending, None
            return reason
        if self._mode == "wait":
            new_map = self._map.version != self._map_version
            return "retry" if new_map or self._step >= self._wait_until else None
        assert self._pursuit is not None
        progress = self._pursuit.progress_m(xy)
        if self._mode == "backout":
            if self._pursuit.finished(xy) or self._monitor.stalled(progress, self._asked_m):
                return "recovery"
            return None
        if self._monitor.stalled(progress, self._asked_m):
            return "stall"
        if self._pursuit.finished(xy):
            return "finished"
        if self._pursuit.cross_track_m(xy) > p.max_deviation_m:
            return "deviation"
        if self._map.version != self._map_version:
            self._map_version = self._map.version
            return "blocked" if self._blocked_ahead() else "map_update"
        if np.hypot(*(xy - self._plan_xy)) >= p.replan_distance_m:
            return "distance"
        return None

    # ---- final approach -------------------------------------------------------------
    def _approach(self, pose: np.ndarray) -> np.ndarray | None:
        """The final approach command, or None when the rover is not (or no longer) in
        that mode (see ``final_approach_m``)."""
        p = self.params
        xy = pose[:2]
        dist = float(np.hypot(*(self._goal - xy)))
        if self._mode == "approach":
            stay = dist < 2.0 * p.final_approach_m and self._clear_to_goal(xy, wide=False)
            stalled = self._monitor.stalled(-dist, self._asked_m)
            command = self._approach_command(pose) if stay and not stalled else None
            if command is not None:
                return command
            self._mode = "follow"
            self._approach_after = self._step + int(math.ceil(p.stall_time_s / self._dt))
            self._pending = "approach"  # plan now
            return None
        if (dist < p.final_approach_m and self._step >= self._approach_after
                and self._clear_to_goal(xy, wide=True)):
            command = self._approach_command(pose)
            if command is not None:
                self._mode = "approach"
                self._monitor.reset()
                self._monitor.stalled(-dist, 0.0)
                self.events.append(Replan(self._step, "approach", "approach"))
                return command
        return None

    def _clear_to_goal(self, xy: np.ndarray, wide: bool) -> bool:
        """True when a rover-wide band (``wide``) or the centre line from ``xy`` to the
        goal crosses no impassable cell."""
        d = self._goal - xy
        n = max(2, int(np.hypot(*d) / self._map.grid.resolution) + 1)
        side = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
        half = self._rover.width_m / 2
        offsets = (-half, 0.0, half) if wide else (0.0,)
        pts = np.concatenate([xy + np.linspace(0, 1, n)[:, None] * d + o * side
                              for o in offsets])
        return not self._any_impassable(pts, outside_blocks=True)

    def _approach_command(self, pose: np.ndarray) -> np.ndarray | None:
        """The arc through the goal, forward or backward (see ``final_approach_m``);
        None when no arc of radius R_mr or more reaches the goal (it lies inside a turning
        circle: the plan's manoeuvre gets there) or the arc is backward and ``reverse``
        is off."""
        pp, rover = self._pursuit_params, self._rover
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = self._goal - pose[:2]
        x, y = c * dx + s * dy, -s * dx + c * dy  # goal in the rover frame
        d2 = x * x + y * y
        reachable = d2 >= 2.0 * rover.min_turn_radius_m * abs(y)  # arc radius >= R_mr
        if not reachable or not (x > 0.0 or (x < 0.0 and self.params.reverse)):
            return None
        direction = 1.0 if x > 0.0 else -1.0
        # the arc through the goal has curvature 2 y / d^2 in the rover frame; driven
        # backward the same steering angle traces the same arc
        steer = rover.steer_angle(2.0 * y / d2) / rover.max_steer_rad
        return np.array([direction * pp.min_speed, np.clip(steer, -1.0, 1.0)], np.float32)

    # ---- the cost map ---------------------------------------------------------------
    @property
    def inflation_m(self) -> float:
        p = self.params
        if p.inflate_m is not None:
            return p.inflate_m
        return self._rover.width_m / 2 if p.planner == "astar" else 0.0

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

    def cost_map(self, roll: float, pitch: float, xy: np.ndarray | None = None) -> np.ndarray:
        """TTA-GEP cost (rows, cols) of the planning grid, inflated: the eq 11 attitude
        limit of (``roll``, ``pitch``) rad within ``attitude_radius_m`` of the rover at
        ``xy`` (m; None: everywhere), zero attitude beyond; impassable within the env's
        ``map_margin_m`` of the edge; raised near impassable cells (``margins``)."""
        p = self.params
        cost = self._zero_attitude_cost().copy()
        if roll != 0.0 or pitch != 0.0:
            tilted = gep_cost(self._features(), self._labels(), p.tta,
                              attitude=(math.degrees(pitch), math.degrees(roll)))
            if xy is None:
                cost = tilted
            else:
                near = self._disk(cost.shape, xy, p.attitude_radius_m)
                cost[near] = tilted[near]
        # the episode ends left_map when the rover's centre is within map_margin_m
        cost = edge_band(cost, self._map.grid.resolution, self._map_margin_m, self._rover)
        r = int(round(self.inflation_m / self._map.grid.resolution))
        if r > 0:
            yy, xx = np.ogrid[-r:r + 1, -r:r + 1]
            grown = binary_dilation(cost >= 1.0, structure=xx * xx + yy * yy <= r * r)
            cost[grown] = 1.0
        cost = clearance_cost(cost, self._map.grid.resolution, self._rover, p.margins)
        return cost

    def _disk(self, shape: tuple[int, ...], xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Boolean mask (rows, cols) of the cells within ``radius_m`` of ``xy``."""
        grid = self._map.grid
        rows, cols = np.ogrid[:shape[0], :shape[1]]
        r0, c0 = grid.world_to_cell(xy)
        r = radius_m / grid.resolution
        return (rows - r0) ** 2 + (cols - c0) ** 2 <= r * r

    def _clear_disk(self, cost: np.ndarray, xy: np.ndarray) -> None:
        """Impassable cells under the footprint at ``xy`` (plus the margin) become the
        costliest passable ones."""
        radius = self._planner_params.footprint_radius_m + self.params.clear_margin_m
        disk = self._disk(cost.shape, xy, radius) & (cost >= 1.0)
        cost[disk] = MAX_PASSABLE_COST

    def _unseen(self) -> np.ndarray | None:
        """Cells (rows, cols) of the map without elevation (never seen), or None when
        every cell has one (the ground truth)."""
        unseen = ~np.isfinite(self._map.grid[ELEVATION])
        return unseen if unseen.any() else None

    def _reverse_ground(self, cost: np.ndarray, xy: np.ndarray) -> np.ndarray | None:
        """The ground reverse legs may cross: ``cost`` with the unseen cells impassable,
        except within ``blind_radius_m`` of the rover at ``xy``; None when the whole map
        has been seen."""
        unseen = self._unseen()
        if unseen is None:
            return None
        blind = unseen & ~self._disk(cost.shape, xy, self.params.blind_radius_m)
        if not blind.any():
            return None
        rev = cost.copy()
        rev[blind] = 1.0
        return rev

    def _near_edge(self, xy: np.ndarray) -> bool:
        """True when a point of ``xy`` (N, 2) lies within the env's ``map_margin_m`` of
        the map edge (or off the map), where the episode would end ``left_map``."""
        grid = self._map.grid
        lo = np.asarray(grid.origin) + self._map_margin_m
        hi = (np.asarray(grid.origin) + np.array(grid.shape[::-1]) * grid.resolution
              - self._map_margin_m)
        return bool(((xy < lo) | (xy > hi)).any())

    def _any_impassable(self, xy: np.ndarray, outside_blocks: bool) -> bool:
        """True when a world point of ``xy`` (N, 2) is on an impassable cell of the current
        map (at zero attitude), or off the map when ``outside_blocks``."""
        m = self._map
        cost = self._zero_attitude_cost()
        inside = m.grid.contains(xy)
        if outside_blocks and not inside.all():
            return True
        row, col = m.grid.world_to_cell(xy[inside]).T
        return bool((cost[row, col] >= 1.0).any())

    def _blind(self, xy: np.ndarray) -> bool:
        """True when a point of ``xy`` (N, 2) lies on a cell never seen."""
        unseen = self._unseen()
        if unseen is None:
            return False
        row, col = self._map.grid.world_to_cell(xy).T
        return bool(unseen[row, col].any())

    def _blocked_ahead(self) -> bool:
        """True when the path still ahead crosses a cell the current map forbids."""
        assert self._pursuit is not None
        return self._any_impassable(self._pursuit.remaining_poses()[:, :2],
                                    outside_blocks=False)

    # ---- planning -------------------------------------------------------------------
    def _score(self, poses: np.ndarray, cost: np.ndarray) -> float:
        """The planner's objective of a path on ``cost`` without the steering terms:
        length plus ``cost_weight`` times the integrated cost, reverse legs times
        ``reverse_weight``, plus ``gear_change_weight`` per cusp."""
        pp, grid = self._planner_params, self._map.grid
        legs = split_at_cusps(poses)
        total = 0.0
        for leg, direction in legs:
            c = path_length(leg) + pp.cost_weight * path_cost(leg, cost, grid.resolution,
                                                              grid.origin)
            total += c * (pp.reverse_weight if direction < 0 else 1.0)
        return total + pp.gear_change_weight * (len(legs) - 1)

    def _attempts(self, widened: bool) -> list[tuple[str, PlannerParams]]:
        """The planner modes to try, in order (see the module docstring)."""
        base = self._planner_params
        reverse = self.params.reverse and self.params.planner == "hybrid_astar"
        if widened:
            return [("widened", replace(base, allow_reverse=reverse,
                                        max_expansions=base.max_expansions
                                        * self.params.widen_factor))]
        attempts = [("forward", base)]
        if reverse:
            attempts.append(("reverse", replace(base, allow_reverse=True)))
        # the mode that answered last goes first: the terrain that needed it is still there
        attempts.sort(key=lambda a: a[0] != self._last_mode)
        if reverse:  # last, when the others fail
            attempts.append(("tight", replace(base, allow_reverse=True, rover=self._rover)))
        return attempts

    def _planning_cost(self, roll: float, pitch: float, xy: np.ndarray) -> np.ndarray:
        """:meth:`cost_map` at this attitude around the rover at ``xy``, with the ground
        under the rover and at the goal passable (see ``clear_margin_m``)."""
        cost = self.cost_map(roll, pitch, xy)
        self._clear_disk(cost, xy)
        self._clear_disk(cost, self._goal)
        return cost

    def _search(self, cost: np.ndarray, pose: np.ndarray, widened: bool
                ) -> tuple[str, np.ndarray, float, int, str]:
        """Plan on ``cost`` (:meth:`_planning_cost`) with the modes of :meth:`_attempts`
        (``tight`` only when the others found nothing, on the cost of zero attitude):
        (mode, poses (N, 3) or (0, 3), their :meth:`_score`, expansions, message of the
        last failure)."""
        grid = self._map.grid
        straight = float(np.hypot(*(self._goal - pose[:2])))
        complete: list[tuple[float, str, np.ndarray]] = []
        partial: list[tuple[str, np.ndarray, float]] = []
        expansions, message = 0, ""
        reverse_cost = self._reverse_ground(cost, pose[:2])
        for mode, params in self._attempts(widened):
            if mode == "tight":
                if complete or partial:
                    break
                cost = self._planning_cost(0.0, 0.0, pose[:2])
                reverse_cost = self._reverse_ground(cost, pose[:2])
            try:
                result = plan(cost, pose, self._goal, resolution=grid.resolution,
                              origin=grid.origin, planner=self.params.planner, params=params,
                              reverse_cost=reverse_cost if params.allow_reverse else None)
            except ValueError as err:  # e.g. the rover was pushed off the map edge
                message = str(err)
                break
            expansions += result.expansions
            if len(result.poses) < 2 or result.status not in ("ok", "timeout"):
                message = result.message or result.status
            elif result.status == "timeout":  # the best partial path: a last resort
                partial.append((mode, result.poses, self._score(result.poses, cost)))
                message = result.message
            else:
                complete.append((self._score(result.poses, cost), mode, result.poses))
                if result.length_m <= self.params.detour_ratio * max(straight, 1.0):
                    break  # no needless detour: the next mode is not needed
        if complete:
            score, mode, poses = min(complete, key=lambda c: c[0])
            return mode, poses, score, expansions, ""
        if partial:
            return (*partial[0], expansions, "")
        return "", np.zeros((0, 3)), math.inf, expansions, message

    def _replan(self, obs: dict, reason: str) -> None:
        """Plan for ``reason`` and adopt, keep or recover (see the module docstring)."""
        p = self.params
        pose, roll, pitch = pose_from_state(obs["state"])
        cost = self._planning_cost(roll, pitch, pose[:2])
        t0 = time.perf_counter()
        widened = reason == "recovery"
        mode, poses, score, expansions, message = self._search(cost, pose, widened)
        spent = time.perf_counter() - t0
        self.planning_time_s += spent
        event = Replan(self._step, reason, "failed", mode, expansions=expansions,
                       time_s=spent, message=message)
        self.events.append(event)
        self._plan_xy = pose[:2].copy()
        self._map_version = self._map.version
        self._monitor.reset()
        if len(poses) >= 2:
            self._failures = 0
            if (reason in ("distance", "map_update") and self._pursuit is not None
                    and self._mode == "follow"
                    and score > (1.0 - p.keep_margin)
                    * self._score(self._pursuit.remaining_poses(), cost)):
                event.result = "kept"
                return
            self._last_mode = mode
            event.result, event.length_m = "new", path_length(poses)
            event.cusps = len(split_at_cusps(poses)) - 1
            self._follow(poses, "follow")
            self._env.set_planned_path(poses[:, :2])
            return
        if self._start_backout(reason):
            return
        self._failures += 1
        self._pursuit = None
        self._mode = "wait"
        self._wait_until = self._step + int(math.ceil(p.retry_after_s / self._dt))
        self.gave_up = self._failures >= p.give_up_after

    def _follow(self, poses: np.ndarray, mode: str) -> None:
        self.path = poses
        self._pursuit = PurePursuit(poses, self._pursuit_params)
        self._mode = mode
        self._monitor.reset()

    def _start_backout(self, reason: str) -> bool:
        """Back out along the driven track (``backout_m``), or straight back along the
        heading when the track is shorter, recording ``reason`` (a stall, or what the
        failed plan was for); False when no back-out is left or allowed, or the straight
        way back crosses impassable ground (the track is trusted: the rover drove it)."""
        p = self.params
        if not p.reverse or self._backouts >= p.max_backouts:
            return False
        track = np.array(self._track)[::-1]  # newest first
        driven = np.r_[0.0, np.cumsum(np.hypot(*np.diff(track[:, :2], axis=0).T))]
        if driven[-1] >= p.backout_m / 2:
            n = int(np.searchsorted(driven, p.backout_m)) + 1
            bins = np.floor(driven[:n] / _BACKOUT_SPACING_M)
            poses = track[:n][np.r_[True, np.diff(bins) > 0]]  # a pose per 0.1 m
            # the rover came this way, whatever the map now says of it
            if len(poses) < 2 or not self._map.grid.contains(poses[:, :2]).all():
                return False
        else:
            here = track[0]
            back = here[:2] - p.backout_m * np.array([math.cos(here[2]), math.sin(here[2])])
            s = np.linspace(0.0, 1.0, int(p.backout_m / _BACKOUT_SPACING_M) + 1)[:, None]
            poses = np.c_[here[:2] + s * (back - here[:2]), np.full(len(s), here[2])]
            far = np.hypot(*(poses[:, :2] - here[:2]).T) > p.blind_radius_m
            if (self._any_impassable(poses[:, :2], outside_blocks=True)
                    or self._near_edge(poses[:, :2]) or self._blind(poses[far, :2])):
                return False
        self._backouts += 1
        self.events.append(Replan(self._step, reason, "backout",
                                  length_m=path_length(poses)))
        self._follow(poses, "backout")
        return True
