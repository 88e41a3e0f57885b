"""The classical navigation stack: map -> TTA-GEP cost -> plan -> follower -> replan.

A :class:`Navigator` drives ``MarsTTA-v0`` through its own action space. It sequences
four parts, each in its own module with its own settings and tests (as Nav2 keeps its
planner, controller and recovery servers apart behind one navigator):

- the planning map (:mod:`marstta.nav.planning_map`): the cost map, with the rover's
  current pitch and roll (paper eq 11) applied around the rover and the planning
  margins (:mod:`marstta.planners.margins`);
- the planner (:func:`marstta.planners.plan`), in the modes below;
- the follower (:mod:`marstta.nav.follower`): pure pursuit closed on the slip it
  estimates from the rover's motion;
- the replan policy (:mod:`marstta.nav.replan_policy`) and the recovery behaviours
  (:mod:`marstta.nav.recovery`).

It asks for a new plan (the *reason*, recorded with every replan in :meth:`stats`):

============  ==========================================================================
reason        when
============  ==========================================================================
start         at reset
distance      after ``replan_distance_m`` of driving; the current plan is kept unless
              the new one is ``keep_margin`` cheaper (the new map or attitude may
              show a better way, but a valid plan is not swapped for an equal one)
map_update    the Navcam map changed and the path ahead's cost per metre rose by more
              than ``keep_margin`` (kept likewise unless the new plan is cheaper)
blocked       the map update put an impassable cell on the path ahead
deviation     the rover strayed more than ``max_deviation_m`` from the path
stall         over ``stall_time_s``, the progress *along the path* was under
              ``stall_fraction`` of the distance the speed commands asked for (a
              planned shunt to and fro is progress; slipping in place is not); the
              rover first backs out (recovery, below)
finished      the path ended short of the goal
retry         a failed plan is tried again after ``retry_after_s`` (or a new map)
recovery      after a back-out (below)
approach      the final approach (below) stalled or lost its way
attitude      (a back-out, not a plan) the roll or pitch stayed over
              ``attitude_limit_deg`` for ``attitude_time_s``
============  ==========================================================================

A plan whose start footprint lies on impassable ground (the rover slid or strayed into a
hazard) is not searched: the record says ``start_occupied`` and the rover retraces its
track to the newest pose whose footprint was clear (within ``retrace_max_m``), then plans
from there (reason ``recovery``). Only when no such pose exists is the ground under the
rover made passable for the plan (``clear_margin_m``), so that it can leave.

Each plan tries planner *modes* in turn, and the record says which one answered:
``forward`` (the paper's forward-only hybrid A*) and ``reverse`` (reverse legs with the
planner's gear-change cost): the mode of the last adopted plan first (forward at the
start), the other when the first fails or its path is over ``detour_ratio`` times the
distance to the goal, the cheaper of the two kept; when both fail, ``tight``: reverse
legs and the rover's full steering lock, without the steering reserve and on the cost
of zero attitude (a rover boxed in by the reserve's wider arcs, or by the eq 11 limit of
a roll it has on a side slope, which moving on will change); in recovery, ``widened``
(``widen_factor`` times the expansions, reverse legs allowed). Every mode plans at the
turning radius the rover achieves on the ground it crosses: R_mr widened by the
understeer the follower measures (achieved over commanded curvature), then by the
steering reserve except in ``tight``. With ``reverse`` off (the
paper's method, agent ``hybrid_gep_fwd``) the rover never drives backward.

The Navcam looks forward, so the rover backs only over ground it has mapped: on a
Navcam map, cells without elevation (never seen) are impassable to reverse legs
(:func:`marstta.planners.plan`'s ``reverse_cost``), except within ``blind_radius_m`` of
the rover (the ground its own deck hides from the mast), and a straight back-out must
cross mapped ground there too. No back-out ends closer to the map edge
than the env's ``map_margin_m``.

Recovery is bounded: a failed plan, a stall, an occupied start or an attitude over the
limit backs the rover out along the track it drove following plans (never along an
earlier back-out: :mod:`marstta.nav.recovery`), at most ``max_backouts`` times per
episode, and replans with the widened search; with no back-out left, a failed plan is
retried every ``retry_after_s``, and ``give_up_after`` consecutive such failures end the
episode (``no_path``). Every back-out is in the replan record with the behaviour's name
as its ``mode``.

The map is the env's ``perception`` (:mod:`marstta.envs.perception`): the privileged
terrain (``ground_truth``) or the map the rover builds from its Navcam frames
(``navcam``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.envs.perception import PERCEPTIONS
from marstta.planners import PlannerParams, plan
from marstta.planners.metrics import path_cost, path_length

from .follower import PathFollower, SlipEstimator, TrackingRecord
from .params import NavigatorParams
from .planning_map import PlanningMap
from .pursuit import split_at_cusps
from .recovery import ForwardTrack, Retrace, WaitRetry
from .replan_policy import ReplanPolicy

#: Reasons for a replan (see the module docstring), in the order of the table.
REASONS = ("start", "distance", "map_update", "blocked", "deviation", "stall", "finished",
           "retry", "recovery", "approach", "attitude")
#: Planner modes a plan can come from.
MODES = ("forward", "reverse", "tight", "widened")
#: Results of a record entry that was a plan (the others: "backout", "approach",
#: "start_occupied").
PLAN_RESULTS = ("new", "kept", "failed")
#: Steps of the curvature ratio that widen the planned turning radius (a few planner
#: settings, each with its cached motion primitives).
_RATIO_STEP = 0.05
#: Seconds of driving the forward track holds.
_TRACK_S = 60.0


def pose_from_state(state: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(x, y, yaw) and (roll, pitch) in radians from the env's ``state`` observation."""
    s = np.asarray(state, dtype=np.float64)
    yaw = math.atan2(s[5], s[6])
    return np.array([s[0], s[1], yaw]), float(s[3]), float(s[4])


@dataclass
class Replan:
    """One entry of the replan record: control ``step``, ``reason`` (:data:`REASONS`),
    ``result`` ("new": the plan was adopted, "kept": the current plan stayed, "failed",
    "backout": a recovery began, "start_occupied": the rover stood on impassable
    ground), the ``mode`` that answered (:data:`MODES`; for a back-out the recovery
    behaviour, :data:`marstta.nav.recovery.RECOVERIES`; "" when none), the adopted path's
    (or back-out's) ``length_m`` and ``cusps``, the searches' ``expansions`` and wall
    ``time_s``, and the ``message`` of a failure."""

    step: int
    reason: str
    result: str
    mode: str = ""
    length_m: float = 0.0
    cusps: int = 0
    expansions: int = 0
    time_s: float = 0.0
    message: str = ""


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
        self._goal = np.asarray(base.goal, dtype=np.float64)
        self._dt = float(base.config.control_dt_s)
        self._env = base
        self._rover = base.rover
        # plan tighter than the rover can steer, so that the follower has steering left
        # to correct its tracking error on the tightest planned arcs
        self._planner_params = replace(p.planner_params,
                                       rover=p.margins.planning_rover(base.rover))
        self._pursuit_params = replace(p.pursuit, rover=base.rover)
        self.costs = PlanningMap(base.perception, p, base.rover, base.map_margin_m,
                                 self._planner_params.footprint_radius_m)
        self._policy = ReplanPolicy(p, self._dt, self._current_score,
                                    self._blocked, self.costs.version)
        self._estimator = SlipEstimator(p.follower, base.rover, self._dt)
        self._track = ForwardTrack(int(_TRACK_S / self._dt))
        self._retrace = Retrace(self._track, p.backout_m, p.retrace_max_m, p.retrace_beyond_m,
                                clear=self._straight_back_clear,
                                on_map=lambda poses: bool(
                                    self.costs.grid.contains(poses[:, :2]).all()),
                                footprint_clear=lambda pose: not self.costs.footprint_occupied(
                                    pose, self._planner_params))
        self._wait = WaitRetry(int(math.ceil(p.retry_after_s / self._dt)), p.give_up_after)
        self._tracking = TrackingRecord()
        self.gave_up = False
        self.path = None
        #: distance (m) from the rover to the path it follows after the last action
        self.cross_track_m: float | None = None
        self.events: list[Replan] = []
        self.planning_time_s = 0.0
        self._step = 0
        self._mode = "follow"  # or "approach", "backout", "wait"
        self._follower: PathFollower | None = None
        self._backouts = 0
        self._approach_after = 0
        self._pending: str | None = None
        self._last_mode = "forward"
        self._tilted_s = 0.0
        self._asked_m = 0.0  # the distance the last action asked for
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # last pose and action
        self._replan(obs, "start")

    def act(self, obs: dict, info: dict) -> np.ndarray:
        """The action for this control step (zeros while there is no path)."""
        self._step += 1
        pose, roll, pitch = pose_from_state(obs["state"])
        if self._last is not None:
            before, action = self._last
            self._estimator.update(before, pose, float(action[0]) * self._rover.max_speed_mps,
                                   self._rover.curvature(float(action[1])
                                                         * self._rover.max_steer_rad),
                                   self._dt)
        if self._mode in ("follow", "approach"):
            self._track.add(pose)
        tilted = max(abs(roll), abs(pitch)) > math.radians(self.params.attitude_limit_deg)
        self._tilted_s = self._tilted_s + self._dt if tilted else 0.0
        action = self._act(obs, pose)
        self._asked_m = float(action[0]) * self._rover.max_speed_mps * self._dt
        self._last = (pose, action)
        self.cross_track_m = (None if self._follower is None
                              else self._follower.pursuit.cross_track_m(pose[:2]))
        if self._mode == "follow" and self.cross_track_m is not None:
            self._tracking.add(self.cross_track_m)
        return action

    def _act(self, obs: dict, pose: np.ndarray) -> np.ndarray:
        if (self._mode in ("follow", "approach")
                and self._tilted_s >= self.params.attitude_time_s
                and self._back_out("back_down", "attitude", pose)):
            self._tilted_s = 0.0
        if self._mode in ("follow", "approach"):
            action = self._approach(pose)
            if action is not None:
                return action
        reason = self._replan_reason(pose[:2])
        if reason == "stall" and self._back_out("retrace", reason, pose):
            reason = None  # back out first, then plan (reason "recovery")
        if reason is not None:
            self._replan(obs, reason)
        if self._follower is None:
            return np.zeros(2, np.float32)
        return self._follower.command(pose)

    def stats(self) -> dict[str, Any]:
        """Planning time (s), the number of replans, the replan record (a list of
        :class:`Replan` as dicts) and the cross-track error of the steps that followed a
        plan (``tracking``: p50, p90 and max in metres) of the episode."""
        return {"planning_time_s": self.planning_time_s,
                "replans": sum(e.result in PLAN_RESULTS for e in self.events),
                "events": [asdict(e) for e in self.events],
                "tracking": self._tracking.summary()}

    # ---- when to plan ---------------------------------------------------------------
    def _replan_reason(self, xy: np.ndarray) -> str | None:
        """Why to plan now, or None (the stall monitor advances one step)."""
        if self._pending is not None:
            reason, self._pending = self._pending, None
            return reason
        if self._mode == "wait":
            new_map = self.costs.version != self._waited_on
            return "retry" if new_map or self._wait.due(self._step) else None
        assert self._follower is not None
        pursuit = self._follower.pursuit
        if self._mode == "backout":
            return "recovery" if self._policy.backing_out(pursuit, xy, self._asked_m) else None
        return self._policy.following(pursuit, xy, self._asked_m, self.costs.version)

    # ---- final approach -------------------------------------------------------------
    def _approach(self, pose: np.ndarray) -> np.ndarray | None:
        """The final approach command, or None when the rover is not (or no longer) in
        that mode (see ``final_approach_m``)."""
        p = self.params
        monitor = self._policy.monitor
        xy = pose[:2]
        dist = float(np.hypot(*(self._goal - xy)))
        if self._mode == "approach":
            stay = dist < 2.0 * p.final_approach_m and self._clear_to_goal(xy, wide=False)
            stalled = monitor.stalled(-dist, self._asked_m)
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
                monitor.reset()
                monitor.stalled(-dist, 0.0)
                self.events.append(Replan(self._step, "approach", "approach"))
                return command
        return None

    def _clear_to_goal(self, xy: np.ndarray, wide: bool) -> bool:
        """True when a rover-wide band (``wide``) or the centre line from ``xy`` to the
        goal crosses no impassable cell."""
        d = self._goal - xy
        n = max(2, int(np.hypot(*d) / self.costs.grid.resolution) + 1)
        side = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
        half = self._rover.width_m / 2
        offsets = (-half, 0.0, half) if wide else (0.0,)
        pts = np.concatenate([xy + np.linspace(0, 1, n)[:, None] * d + o * side
                              for o in offsets])
        return not self.costs.any_impassable(pts, outside_blocks=True)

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

    # ---- planning -------------------------------------------------------------------
    def _score(self, poses: np.ndarray, cost: np.ndarray) -> float:
        """The planner's objective of a path on ``cost`` without the steering terms:
        length plus ``cost_weight`` times the integrated cost, reverse legs times
        ``reverse_weight``, plus ``gear_change_weight`` per cusp (0 for a single pose)."""
        pp, grid = self._planner_params, self.costs.grid
        if len(poses) < 2:
            return 0.0
        legs = split_at_cusps(poses)
        total = 0.0
        for leg, direction in legs:
            c = path_length(leg) + pp.cost_weight * path_cost(leg, cost, grid.resolution,
                                                              grid.origin)
            total += c * (pp.reverse_weight if direction < 0 else 1.0)
        return total + pp.gear_change_weight * (len(legs) - 1)

    def _current_score(self, poses: np.ndarray) -> float:
        """:meth:`_score` on the current map at zero attitude."""
        return self._score(poses, self.costs.level_cost())

    def _blocked(self, poses: np.ndarray) -> bool:
        """True when ``poses`` (N, 3) cross a cell the current map forbids."""
        return self.costs.any_impassable(poses[:, :2], outside_blocks=False)

    def _turning_rover(self) -> RoverSpec:
        """The rover as it turns on the ground it crosses: R_mr over the achieved-over-
        commanded curvature ratio the follower measures (in steps of
        ``_RATIO_STEP``; never tighter than R_mr: an oversteering rover keeps the
        reserve)."""
        ratio = self._estimator.curvature_ratio
        lo = self.params.follower.ratio_range[0]
        ratio = min(1.0, max(lo, round(ratio / _RATIO_STEP) * _RATIO_STEP))
        return replace(self._rover, min_turn_radius_m=self._rover.min_turn_radius_m / ratio)

    def _attempts(self, widened: bool) -> list[tuple[str, PlannerParams]]:
        """The planner modes to try, in order (see the module docstring), at the turning
        radius the rover achieves now (:meth:`_turning_rover`)."""
        turning = self._turning_rover()
        base = replace(self._planner_params,
                       rover=self.params.margins.planning_rover(turning))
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
            attempts.append(("tight", replace(base, allow_reverse=True, rover=turning)))
        return attempts

    def _planning_cost(self, roll: float, pitch: float, xy: np.ndarray,
                       occupied: bool) -> np.ndarray:
        """The planning map's cost at this attitude around the rover at ``xy``, with the
        ground at the goal passable, and under the rover what the attitude limit or the
        inflation closed; impassable ground under it too only when it stands on it
        (``occupied``) and could not retrace out of it (see ``clear_margin_m``)."""
        cost = self.costs.cost_map(roll, pitch, xy)
        self.costs.clear_disk(cost, xy, hazards=occupied)
        self.costs.clear_disk(cost, self._goal, hazards=True)
        return cost

    def _search(self, cost: np.ndarray, pose: np.ndarray, widened: bool, occupied: bool
                ) -> tuple[str, np.ndarray, float, int, str]:
        """Plan on ``cost`` (:meth:`_planning_cost`) with the modes of :meth:`_attempts`
        (``tight`` only when the others found nothing, on the cost of zero attitude):
        (mode, poses (N, 3) or (0, 3), their :meth:`_score`, expansions, message of the
        last failure)."""
        grid = self.costs.grid
        straight = float(np.hypot(*(self._goal - pose[:2])))
        complete: list[tuple[float, str, np.ndarray]] = []
        partial: list[tuple[str, np.ndarray, float]] = []
        expansions, message = 0, ""
        reverse_cost = self.costs.reverse_ground(cost, pose[:2])
        for mode, params in self._attempts(widened):
            if mode == "tight":
                if complete or partial:
                    break
                cost = self._planning_cost(0.0, 0.0, pose[:2], occupied)
                reverse_cost = self.costs.reverse_ground(cost, pose[:2])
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
        pose, roll, pitch = pose_from_state(obs["state"])
        occupied = self.costs.footprint_occupied(pose, self._planner_params)
        if occupied:
            self.events.append(Replan(self._step, reason, "start_occupied",
                                      message="the footprint touches impassable ground"))
            if self._back_out("retrace", reason, pose, to_clear=True):
                return
        cost = self._planning_cost(roll, pitch, pose[:2], occupied)
        t0 = time.perf_counter()
        mode, poses, score, expansions, message = self._search(
            cost, pose, widened=reason == "recovery", occupied=occupied)
        spent = time.perf_counter() - t0
        self.planning_time_s += spent
        event = Replan(self._step, reason, "failed", mode, expansions=expansions,
                       time_s=spent, message=message)
        self.events.append(event)
        self._policy.planned(pose[:2], self.costs.version)
        if len(poses) >= 2:
            self._wait.succeeded()
            ahead = (None if self._follower is None or self._mode != "follow"
                     else self._follower.pursuit.remaining_poses())
            if (ahead is not None and len(ahead) >= 2
                    and self._policy.keeps(reason, score, self._score(ahead, cost))):
                event.result = "kept"
                self._policy.scored(self._follower.pursuit)
                return
            self._last_mode = mode
            event.result, event.length_m = "new", path_length(poses)
            event.cusps = len(split_at_cusps(poses)) - 1
            self._follow(poses, "follow")
            self._policy.scored(self._follower.pursuit)
            self._env.set_planned_path(poses[:, :2])
            return
        if self._back_out("retrace", reason, pose):
            return
        self._follower = None
        self._mode = "wait"
        self._waited_on = self.costs.version
        self.gave_up = self._wait.fail(self._step)

    def _follow(self, poses: np.ndarray, mode: str) -> None:
        self.path = poses
        self._follower = PathFollower(poses, self._pursuit_params, self.params.follower,
                                      self._estimator, self.costs.side_clearance_m,
                                      slow_within_m=self.params.margins.clearance_m)
        self._mode = mode
        self._policy.monitor.reset()

    # ---- recovery -------------------------------------------------------------------
    def _straight_back_clear(self, poses: np.ndarray) -> bool:
        """True when a straight back-out ``poses`` (N, 3) crosses no impassable ground,
        keeps off the map edge, and crosses only mapped ground beyond ``blind_radius_m``."""
        far = np.hypot(*(poses[:, :2] - poses[0, :2]).T) > self.params.blind_radius_m
        return not (self.costs.any_impassable(poses[:, :2], outside_blocks=True)
                    or self.costs.near_edge(poses[:, :2]) or self.costs.blind(poses[far, :2]))

    def _back_out(self, behaviour: str, reason: str, pose: np.ndarray,
                  to_clear: bool = False) -> bool:
        """Start the recovery ``behaviour`` (``retrace`` or ``back_down``) for ``reason``:
        back along the forward track, ``backout_m`` or (``to_clear``) to the newest pose
        whose footprint was clear; False when no back-out is left or allowed or none can
        be driven."""
        p = self.params
        if not p.reverse or self._backouts >= p.max_backouts:
            return False
        poses = self._retrace.to_clear(pose) if to_clear else self._retrace.to_distance(pose)
        if poses is None:
            return False
        self._backouts += 1
        self.events.append(Replan(self._step, reason, "backout", behaviour,
                                  length_m=path_length(poses)))
        self._follow(poses, "backout")
        return True
