"""The follower: its slip estimate against known slip, and the compensation against pure
pursuit on a kinematic rover that slides downhill and understeers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from kinematic import DT

from marstta.core.rover import RoverSpec
from marstta.nav.follower import FollowerParams, PathFollower, SlipEstimator, TrackingRecord
from marstta.nav.pursuit import PursuitParams

ROVER = RoverSpec()
#: Closer than this (m) to impassable ground the follower slows down.
SLOW_M = 0.25


def slipping_step(pose, action, slip=0.0, drift=0.0, ratio=1.0, rover=ROVER):
    """One control step of a rover that travels ``1 - slip`` of the commanded distance,
    slides ``drift`` metres sideways (to its right, -y of the world when heading +x) per
    metre commanded, and turns ``ratio`` of the commanded curvature."""
    x, y, yaw = pose
    asked = float(action[0]) * rover.max_speed_mps * DT
    ds = (1.0 - slip) * asked
    k = ratio * rover.curvature(float(action[1]) * rover.max_steer_rad)
    side = -drift * abs(asked)
    return np.array([x + ds * math.cos(yaw) - side * math.sin(yaw),
                     y + ds * math.sin(yaw) + side * math.cos(yaw), yaw + ds * k])


def drive(path, pose, steps, params, **slip):
    """Poses (steps + 1, 3) of the slipping rover following ``path`` with ``params``."""
    estimator = SlipEstimator(params, ROVER, DT)
    follower = PathFollower(path, PursuitParams(rover=ROVER), params, estimator,
                            clearance_m=lambda xy: math.inf, slow_within_m=SLOW_M)
    trace, last = [np.asarray(pose, float)], None
    for _ in range(steps):
        pose = trace[-1]
        if last is not None:
            estimator.update(last[0], pose, float(last[1][0]) * ROVER.max_speed_mps,
                             ROVER.curvature(float(last[1][1]) * ROVER.max_steer_rad), DT)
        action = follower.command(pose)
        last = (pose, action)
        trace.append(slipping_step(pose, action, **slip))
    return np.array(trace), estimator


@pytest.mark.parametrize("slip,angle_deg,ratio", [(0.0, 0.0, 1.0), (0.3, 5.0, 0.8),
                                                   (0.6, -8.0, 1.2)])
def test_the_estimate_converges_to_the_slip_it_is_given(slip, angle_deg, ratio):
    est = SlipEstimator(FollowerParams(), ROVER, DT)
    pose = np.zeros(3)
    k = 0.8 * ROVER.curvature(ROVER.max_steer_rad)
    v = 0.25
    for _ in range(200):
        ds_cmd = v * DT
        travel = (1 - slip) * ds_cmd / math.cos(math.radians(angle_deg))
        heading = pose[2] + math.radians(angle_deg)
        dyaw = ratio * k * (1 - slip) * ds_cmd
        after = pose + [travel * math.cos(heading), travel * math.sin(heading), dyaw]
        est.update(pose, after, v, k, DT)
        pose = after
    assert est.slip == pytest.approx(slip, abs=1e-3)
    assert est.slip_angle(1.0) == pytest.approx(math.radians(angle_deg), abs=1e-3)
    assert est.slip_angle(-1.0) == 0.0  # nothing was learned in reverse
    assert est.curvature_ratio == pytest.approx(ratio, abs=1e-3)


def test_standing_still_teaches_nothing():
    est = SlipEstimator(FollowerParams(), ROVER, DT)
    for _ in range(50):
        est.update(np.zeros(3), np.zeros(3), 0.0, 0.1, DT)
    assert (est.slip, est.slip_angle(1.0), est.curvature_ratio) == (0.0, 0.0, 1.0)


def test_the_follower_holds_the_line_that_pure_pursuit_drifts_off():
    """Sliding 0.1 m sideways per metre (a side slope): pure pursuit settles at the offset
    that points its nose at the target, about L_d tan(atan 0.1) = 0.15 m downhill; the
    follower steers its travel at the target and holds the line."""
    path = np.c_[np.linspace(0, 40, 161), np.zeros(161), np.zeros(161)]
    pure, _ = drive(path, (0, 0, 0), 400, FollowerParams(compensate=False), drift=0.1)
    comp, est = drive(path, (0, 0, 0), 400, FollowerParams(), drift=0.1)
    late = slice(150, 400)
    assert np.mean(pure[late, 1]) < -0.12
    assert np.abs(comp[late, 1]).max() < 0.03
    assert est.slip_angle(1.0) == pytest.approx(-math.atan(0.1), abs=0.01)


def test_the_follower_turns_on_a_rover_that_understeers():
    """A 7 m arc on a rover that turns 0.75 of what it steers: pure pursuit drifts outward
    of the arc (6 cm); the follower's curvature feed-forward keeps it within 2 cm."""
    r = 7.0
    t = np.linspace(0, math.pi, 400)
    path = np.c_[r * np.sin(t), r * (1 - np.cos(t)), t]
    pure, _ = drive(path, (0, 0, 0), 250, FollowerParams(compensate=False), ratio=0.75)
    comp, est = drive(path, (0, 0, 0), 250, FollowerParams(), ratio=0.75)

    def outward(trace):
        return np.hypot(trace[:, 0], trace[:, 1] - r) - r

    late = slice(100, 250)
    assert np.mean(outward(pure[late])) > 0.05
    assert np.abs(outward(comp[late])).max() < 0.02
    assert est.curvature_ratio == pytest.approx(0.75, abs=0.02)


def test_the_speed_falls_near_hazards_and_on_high_slip():
    path = np.c_[np.linspace(0, 10, 41), np.zeros(41), np.zeros(41)]
    p = FollowerParams()
    est = SlipEstimator(p, ROVER, DT)
    clearance = {"m": math.inf}
    follower = PathFollower(path, PursuitParams(rover=ROVER), p, est,
                            clearance_m=lambda xy: clearance["m"], slow_within_m=SLOW_M)
    assert follower.speed_scale(np.zeros(2)) == 1.0
    clearance["m"] = 0.0  # the side touches impassable ground
    assert follower.speed_scale(np.zeros(2)) == pytest.approx(p.min_speed_scale)
    clearance["m"] = SLOW_M / 2
    assert follower.speed_scale(np.zeros(2)) == pytest.approx((1 + p.min_speed_scale) / 2)
    clearance["m"] = math.inf
    est.slip = 1.0
    assert follower.speed_scale(np.zeros(2)) == pytest.approx(p.min_speed_scale)
    fast = follower.command(np.array([0.0, 0.0, 0.0]))
    est.slip = 0.0
    assert fast[0] < follower.command(np.array([0.0, 0.0, 0.0]))[0]


def test_the_tracking_record_summarises_its_errors():
    rec = TrackingRecord()
    assert rec.summary()["cross_track_p90_m"] is None
    for e in np.linspace(0.0, 1.0, 101):
        rec.add(e)
    s = rec.summary()
    assert s["cross_track_p50_m"] == pytest.approx(0.5)
    assert s["cross_track_p90_m"] == pytest.approx(0.9)
    assert s["cross_track_max_m"] == 1.0


@pytest.mark.parametrize("field,value", [("slip_time_s", 0.0), ("ratio_range", (1.2, 1.5)),
                                         ("min_speed_scale", 1.5), ("compensate", 1)])
def test_bad_follower_settings_are_refused(field, value):
    with pytest.raises(ValueError, match=field):
        FollowerParams(**{field: value})
