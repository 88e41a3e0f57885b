"""Path following: pure pursuit within the rover's steering limit.

Pure pursuit (Coulter 1992, "Implementation of the Pure Pursuit Path Tracking
Algorithm") steers along the arc through the rover and a target point one
look-ahead distance ahead on the path: curvature ``k = 2 sin(alpha) / L_d`` with
``alpha`` the bearing of the target in the rover frame. The command is the action
of ``MarsTTA-v0``: speed as a fraction of the top speed, and steering as a fraction
of the maximum steering angle ``theta_ma = atan(L / R_mr)`` (paper eq 16), the
steering angle of curvature ``k`` being ``atan(k L)``.

Paths with reverse legs (a planner's ``allow_reverse``) are cut at their cusps and
followed leg by leg. On a reverse leg the rover is a forward car seen from its rear:
heading ``yaw + pi``, and the steering angle of the rear-frame curvature negated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.core.validation import positive, unit_interval


@dataclass(frozen=True)
class PursuitParams:
    """Pure pursuit settings.

    ``rover`` the vehicle (L and R_mr of Table 3); ``lookahead_m`` 1.5 (one rover
    length of the default rover); ``cruise_speed`` 1.0 and
    ``turn_speed`` 0.8 (fractions of the top speed, on a straight and at full lock: at
    0.3 m/s on the 5 m circle the lateral acceleration is 0.02 m/s^2, no reason to
    slow down much);
    ``slowdown_m`` 1.0: the speed ramps down over the last metres of a leg, not
    below ``min_speed`` 0.5. A leg ends when the rover, within ``end_zone_m`` 1.0 of the
    leg's last point, is no more than ``cusp_tolerance_m`` 0.1 short of the line
    through that point across the leg's last step: it has reached or passed the end,
    however short the leg (a distance tolerance alone would end a 0.5 m leg almost at
    its start).
    """

    rover: RoverSpec = field(default_factory=RoverSpec)
    lookahead_m: float = 1.5
    cruise_speed: float = 1.0
    turn_speed: float = 0.8
    slowdown_m: float = 1.0
    min_speed: float = 0.5
    cusp_tolerance_m: float = 0.1
    end_zone_m: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.rover, RoverSpec):
            raise ValueError(f"rover must be a RoverSpec, got {type(self.rover).__name__}")
        positive("lookahead_m", self.lookahead_m)
        unit_interval("cruise_speed", self.cruise_speed)
        unit_interval("turn_speed", self.turn_speed)
        positive("slowdown_m", self.slowdown_m)
        unit_interval("min_speed", self.min_speed)
        positive("cusp_tolerance_m", self.cusp_tolerance_m)
        positive("end_zone_m", self.end_zone_m)


def split_at_cusps(path: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Legs of constant direction of a (N, 3) path: [(poses, +1 forward or -1 reverse)].

    A step is reverse when its displacement points against the pose's heading.
    """
    d = np.diff(path[:, :2], axis=0)
    heading = np.stack([np.cos(path[:-1, 2]), np.sin(path[:-1, 2])], axis=1)
    direction = np.where((d * heading).sum(axis=1) < 0.0, -1.0, 1.0)
    cuts = np.flatnonzero(np.diff(direction) != 0) + 1  # first step of each new leg
    legs, start = [], 0
    for stop in [*cuts.tolist(), len(direction)]:
        legs.append((path[start:stop + 1], float(direction[start])))
        start = stop
    return legs


class _Leg:
    """One leg of constant direction: arc length, forward-only progress, its end."""

    def __init__(self, poses: np.ndarray, direction: float) -> None:
        self.xy = poses[:, :2]
        self.direction = direction
        self.s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(self.xy, axis=0).T))]
        self.index = 0  # closest vertex so far: the rover never goes back along a leg
        last = self.xy[-1] - self.xy[-2]
        self._end_dir = last / max(float(np.hypot(*last)), 1e-12)

    @property
    def length_m(self) -> float:
        return float(self.s[-1])

    def progress(self, xy: np.ndarray) -> float:
        """Arc length (m) of the projection of ``xy`` on the step that leaves its closest
        vertex so far (the vertex index never decreases)."""
        window = slice(self.index, min(len(self.xy), self.index + 200))
        self.index += int(np.argmin(np.hypot(*(self.xy[window] - xy).T)))
        i = min(self.index, len(self.xy) - 2)
        seg = self.xy[i + 1] - self.xy[i]
        length = float(np.hypot(*seg))
        if length < 1e-12:
            return float(self.s[i])
        return float(self.s[i] + np.clip(np.dot(xy - self.xy[i], seg) / length, 0.0, length))

    def reached_end(self, xy: np.ndarray, params: PursuitParams) -> bool:
        """True within ``end_zone_m`` of the last point and at most ``cusp_tolerance_m``
        short of the line across the last step (see :class:`PursuitParams`)."""
        d = xy - self.xy[-1]
        return (float(np.hypot(*d)) < params.end_zone_m
                and float(np.dot(d, self._end_dir)) >= -params.cusp_tolerance_m)

    def lateral_m(self, xy: np.ndarray) -> float:
        """Signed distance (m) from ``xy`` to the step that leaves the closest vertex so
        far, positive when ``xy`` lies left of the leg's direction of travel."""
        i = min(self.index, len(self.xy) - 2)
        seg = self.xy[i + 1] - self.xy[i]
        length = float(np.hypot(*seg))
        d = xy - self.xy[i]
        if length < 1e-12:
            return float(np.hypot(*d))
        t = float(np.clip(np.dot(d, seg) / length, 0.0, length))
        off = d - t * seg / length
        side = 1.0 if seg[0] * d[1] - seg[1] * d[0] >= 0.0 else -1.0
        return side * float(np.hypot(*off))

    def point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` (m); past the end, on the line the last step
        points along (so that a rover aiming there arrives along the leg's end tangent,
        not cutting to the end point)."""
        if s > self.length_m:
            return self.xy[-1] + (s - self.length_m) * self._end_dir
        return np.array([np.interp(s, self.s, self.xy[:, 0]), np.interp(s, self.s, self.xy[:, 1])])


class PurePursuit:
    """Follows one path of poses (N, 3) x, y, yaw in world metres and radians."""

    def __init__(self, path: np.ndarray, params: PursuitParams | None = None) -> None:
        p = np.asarray(path, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.isfinite(p).all():
            raise ValueError(f"path must be (N >= 2, 3) finite poses, got {p.shape}")
        self.params = PursuitParams() if params is None else params
        split = split_at_cusps(p)
        self.legs = [_Leg(poses, d) for poses, d in split]
        self._poses = p
        self._starts = np.r_[0, np.cumsum([len(poses) - 1 for poses, _ in split])[:-1]]
        self._leg = 0

    @property
    def leg(self) -> _Leg:
        return self.legs[self._leg]

    @property
    def length_m(self) -> float:
        return float(sum(leg.length_m for leg in self.legs))

    def progress_m(self, xy: np.ndarray) -> float:
        """Path length (m) driven so far along the path: legs done plus the progress on
        the current leg. It never decreases, so shunting to and fro adds nothing."""
        return sum(leg.length_m for leg in self.legs[:self._leg]) + self.leg.progress(xy)

    def finished(self, xy: np.ndarray) -> bool:
        """True when the rover at ``xy`` has reached the end of the last leg."""
        return self._leg == len(self.legs) - 1 and self.leg.reached_end(xy, self.params)

    def remaining_poses(self) -> np.ndarray:
        """The poses (N, 3) still ahead: from the closest vertex of the current leg on."""
        return self._poses[self._starts[self._leg] + self.leg.index:]

    def cross_track_m(self, xy: np.ndarray) -> float:
        """Distance (m) from ``xy`` to the current leg ahead: to the step that leaves
        its closest vertex so far."""
        self.leg.progress(xy)
        return abs(self.leg.lateral_m(xy))

    def command(self, pose: np.ndarray, heading_offset: float = 0.0,
                curvature_scale: float = 1.0, speed_scale: float = 1.0) -> np.ndarray:
        """Action (speed, steering) in [-1, 1] for the rover at ``pose`` (x, y, yaw).

        A follower that knows the rover's slip passes it here: ``heading_offset`` (rad)
        the direction of travel less the facing (the target is steered at with the
        travel, not the nose), ``curvature_scale`` the command per unit of curvature
        wanted (1 / the achieved-over-commanded ratio), ``speed_scale`` in (0, 1] a
        slow-down. The defaults are pure pursuit."""
        pp = self.params
        x, y, yaw = (float(v) for v in pose[:3])
        xy = np.array([x, y])
        leg = self.leg
        s_here = leg.progress(xy)
        last = self._leg == len(self.legs) - 1
        if not last and leg.reached_end(xy, pp):
            self._leg += 1  # at the cusp: the next leg
            return self.command(pose, heading_offset, curvature_scale, speed_scale)
        if last and leg.reached_end(xy, pp):
            return np.zeros(2, np.float32)  # at the end of the path: stop
        target = leg.point_at(s_here + pp.lookahead_m)
        dx, dy = target - xy
        dist = math.hypot(dx, dy)
        if dist < 1e-6:
            return np.zeros(2, np.float32)
        facing = (yaw if leg.direction > 0 else yaw + math.pi) + heading_offset
        alpha = math.atan2(dy, dx) - facing
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        curvature = curvature_scale * 2.0 * math.sin(alpha) / dist
        steer = leg.direction * pp.rover.steer_angle(curvature) / pp.rover.max_steer_rad
        steer = max(-1.0, min(1.0, steer))
        speed = pp.cruise_speed + (pp.turn_speed - pp.cruise_speed) * abs(steer)
        if abs(alpha) > math.pi / 2:  # target behind: turn at the slow speed
            speed = pp.turn_speed
        speed *= max(pp.min_speed, min(1.0, (leg.length_m - s_here) / pp.slowdown_m))
        speed *= speed_scale
        return np.array([leg.direction * speed, steer], np.float32)
