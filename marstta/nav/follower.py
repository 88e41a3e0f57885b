"""The controller of the navigation stack: pure pursuit closed on what the rover does.

Pure pursuit (:mod:`marstta.nav.pursuit`) steers the nose at a point ahead on the path,
as if the rover went where it points and turned as it steers. On soft ground and side
slopes it does neither: it slides downhill (a slip angle between its travel and its
heading), understeers (it turns less than the steering asks) and slips along its
heading. MER and MSL measure this with visual odometry against the wheel odometry and
correct for it (Helmick et al. 2004, "Path following using visual odometry for a Mars
rover in high-slip environments"). :class:`SlipEstimator` does the same from the env's
pose, step by step; :class:`PathFollower` uses the estimate

- as feed-forward: the target is steered at with the direction of travel, not the nose
  (the slip angle), and the curvature command is divided by the achieved-over-commanded
  ratio (the understeer);
- with pure pursuit's own feedback on the cross-track and heading error (the target
  point one look-ahead ahead on the path);
- to slow down near impassable ground and on high slip (the cost-regulated speed of
  Nav2's Regulated Pure Pursuit).

It records the cross-track error of every step it follows a plan (:meth:`tracking`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.core.validation import positive, unit_interval

from .pursuit import PurePursuit, PursuitParams


@dataclass(frozen=True)
class FollowerParams:
    """Slip estimation and compensation of :class:`PathFollower` (metres, seconds).

    ``slip_time_s`` 2.0: time constant of the estimates' moving averages.
    ``min_step_m`` 0.01: steps that travel less update no estimate.
    ``turning_share`` 0.25: the curvature ratio is estimated on steps whose command is at
    least this share of full lock and whose steering held within ``steady_steer`` 0.1 of
    the previous step's (the steering servo has caught up).
    ``max_slip_angle_deg`` 15 and ``ratio_range`` (0.6, 1.5): the compensation's limits.
    ``compensate`` True: use the estimates; False: pure pursuit (the estimates are kept).
    Closer to impassable ground than the plan's clearance band (the follower's
    ``slow_within_m``) the speed falls linearly to ``min_speed_scale`` 0.5 at contact;
    ``slow_slip`` 0.3: longitudinal slip above this lowers the speed likewise, to
    ``min_speed_scale`` at slip 1.
    """

    slip_time_s: float = 2.0
    min_step_m: float = 0.01
    turning_share: float = 0.25
    steady_steer: float = 0.1
    max_slip_angle_deg: float = 15.0
    ratio_range: tuple[float, float] = (0.6, 1.5)
    compensate: bool = True
    slow_slip: float = 0.3
    min_speed_scale: float = 0.5

    def __post_init__(self) -> None:
        for name in ("slip_time_s", "min_step_m", "max_slip_angle_deg"):
            positive(name, getattr(self, name))
        for name in ("turning_share", "steady_steer", "slow_slip", "min_speed_scale"):
            unit_interval(name, getattr(self, name))
        lo, hi = self.ratio_range
        if not 0.0 < lo <= 1.0 <= hi:
            raise ValueError(f"ratio_range must satisfy 0 < lo <= 1 <= hi, got {self.ratio_range}")
        if not isinstance(self.compensate, bool):
            raise ValueError(f"compensate must be a bool, got {self.compensate!r}")


class SlipEstimator:
    """Slip of the rover from its motion over each control step of ``dt_s`` seconds.

    From the pose before and after a step, and the step's commanded speed (m/s, signed)
    and curvature (1/m): the travel along the heading ``ds`` and across it ``dl``, and
    the turn ``dyaw``. Moving averages (time constant ``slip_time_s``) of

    - ``slip``: longitudinal slip ``1 - ds / ds_commanded`` (0 rolling freely, 1 in place);
    - ``slip_angle(direction)``: the direction of travel less the facing, rad, left
      positive, per driving direction (+1 forward, -1 reverse);
    - ``curvature_ratio``: ``dyaw / (kappa ds)``, achieved over commanded curvature, on
      turning steps (1 when the rover turns as told).
    """

    def __init__(self, params: FollowerParams, rover: RoverSpec, dt_s: float) -> None:
        self.params = params
        self._alpha = 1.0 - math.exp(-positive("dt_s", dt_s) / params.slip_time_s)
        self._turning = params.turning_share * rover.curvature(rover.max_steer_rad)
        self.slip = 0.0
        self.curvature_ratio = 1.0
        self._angle = {1.0: 0.0, -1.0: 0.0}
        self._last_curvature = 0.0
        self._full_lock = rover.curvature(rover.max_steer_rad)

    def slip_angle(self, direction: float) -> float:
        return self._angle[1.0 if direction >= 0 else -1.0]

    def _mix(self, old: float, new: float) -> float:
        return old + self._alpha * (new - old)

    def update(self, before: np.ndarray, after: np.ndarray, speed_mps: float,
               curvature: float, dt_s: float) -> None:
        """One step from pose ``before`` to ``after`` ((3,) x, y, yaw) under the command
        ``speed_mps`` (signed) and ``curvature`` (1/m) held for ``dt_s`` seconds."""
        p = self.params
        c, s = math.cos(before[2]), math.sin(before[2])
        dx, dy = after[0] - before[0], after[1] - before[1]
        ds, dl = c * dx + s * dy, -s * dx + c * dy
        dyaw = math.atan2(math.sin(after[2] - before[2]), math.cos(after[2] - before[2]))
        asked = speed_mps * dt_s
        steady = abs(curvature - self._last_curvature) <= p.steady_steer * self._full_lock
        self._last_curvature = curvature
        if abs(asked) < p.min_step_m or math.hypot(ds, dl) < p.min_step_m / 4:
            return
        direction = 1.0 if asked > 0 else -1.0
        self.slip = self._mix(self.slip, float(np.clip(1.0 - ds / asked, -1.0, 1.0)))
        if abs(ds) < p.min_step_m or ds * direction <= 0.0:
            return  # travelling against the command: no direction of travel to learn
        angle = math.atan2(direction * dl, direction * ds)
        self._angle[direction] = self._mix(self._angle[direction], angle)
        if steady and abs(curvature) >= self._turning:
            ratio = float(np.clip(dyaw / (curvature * ds), 0.0, 2.0))
            self.curvature_ratio = self._mix(self.curvature_ratio, ratio)


class PathFollower:
    """Follows one path (N, 3) with pure pursuit and the slip compensation of the module
    docstring. ``clearance_m(xy)`` gives the distance (m) from the rover's side to the
    nearest impassable cell for the rover centred at ``xy`` (2,); closer than
    ``slow_within_m`` (m, the plan's clearance band) the rover slows down."""

    def __init__(self, path: np.ndarray, pursuit: PursuitParams, params: FollowerParams,
                 estimator: SlipEstimator, clearance_m: Callable[[np.ndarray], float],
                 slow_within_m: float) -> None:
        self.pursuit = PurePursuit(path, pursuit)
        self.params = params
        self.estimator = estimator
        self._clearance_m = clearance_m
        self._slow_within_m = slow_within_m

    def speed_scale(self, xy: np.ndarray) -> float:
        """The regulated speed's factor in [``min_speed_scale``, 1] at ``xy``."""
        p = self.params
        floor = p.min_speed_scale
        near = float(np.clip(self._clearance_m(xy) / max(self._slow_within_m, 1e-9), 0.0, 1.0))
        scale = floor + (1.0 - floor) * near
        excess = max(self.estimator.slip - p.slow_slip, 0.0) / max(1.0 - p.slow_slip, 1e-9)
        return float(min(scale, 1.0 - (1.0 - floor) * min(excess, 1.0)))

    def command(self, pose: np.ndarray) -> np.ndarray:
        """Action (speed, steering) in [-1, 1] for the rover at ``pose`` (x, y, yaw)."""
        p = self.params
        if not p.compensate:
            return self.pursuit.command(pose)
        lo, hi = p.ratio_range
        limit = math.radians(p.max_slip_angle_deg)
        offset = float(np.clip(self.estimator.slip_angle(self.pursuit.leg.direction),
                               -limit, limit))
        scale = 1.0 / float(np.clip(self.estimator.curvature_ratio, lo, hi))
        return self.pursuit.command(pose, heading_offset=offset, curvature_scale=scale,
                                    speed_scale=self.speed_scale(np.asarray(pose[:2])))


class TrackingRecord:
    """Cross-track errors (m) of the steps that followed a plan, and their summary."""

    def __init__(self) -> None:
        self.errors: list[float] = []

    def add(self, error_m: float) -> None:
        self.errors.append(float(error_m))

    def summary(self) -> dict[str, float | None]:
        """``cross_track_p50_m``, ``_p90_m``, ``_max_m`` (None with no step)."""
        if not self.errors:
            return {"cross_track_p50_m": None, "cross_track_p90_m": None,
                    "cross_track_max_m": None}
        e = np.asarray(self.errors)
        return {"cross_track_p50_m": float(np.percentile(e, 50)),
                "cross_track_p90_m": float(np.percentile(e, 90)),
                "cross_track_max_m": float(e.max())}
