"""Pure pursuit: straight lines, arcs, the steering limit and reverse legs."""

import math

import numpy as np
import pytest

from marstta.nav.pursuit import PurePursuit, PursuitParams, split_at_cusps


def simulate(path, pose, steps=400, dt=0.2, v_max=0.3, params=None):
    """Kinematic bicycle driven by the controller; returns the visited poses."""
    pp = params or PursuitParams()
    ctrl = PurePursuit(path, pp)
    x, y, yaw = pose
    out = [(x, y, yaw)]
    for _ in range(steps):
        speed, steer = ctrl.command(np.array([x, y, yaw]))
        v = speed * v_max
        k = math.tan(steer * pp.rover.max_steer_rad) / pp.rover.length_m
        x += v * math.cos(yaw) * dt
        y += v * math.sin(yaw) * dt
        yaw += v * k * dt
        out.append((x, y, yaw))
    return np.array(out)


def test_straight_line_is_held():
    path = np.c_[np.linspace(0, 20, 81), np.zeros(81), np.zeros(81)]
    trace = simulate(path, (0.0, 0.5, 0.0))
    assert abs(trace[-1, 1]) < 0.05  # converged onto the line
    assert trace[-1, 0] > 19.0


def test_commands_stay_within_the_limits():
    rng = np.random.default_rng(0)
    path = np.c_[np.cumsum(rng.uniform(0.1, 0.3, 60)), np.cumsum(rng.normal(0, 0.2, 60)),
                 np.zeros(60)]
    path[1:, 2] = np.arctan2(np.diff(path[:, 1]), np.diff(path[:, 0]))
    ctrl = PurePursuit(path)
    for pose in rng.uniform([-2, -2, -np.pi], [15, 5, np.pi], (200, 3)):
        a = ctrl.command(pose)
        assert a.shape == (2,) and np.all(np.abs(a) <= 1.0)


def test_full_lock_arc_is_followed():
    r = 5.0  # R_mr: the tightest arc the rover can drive
    t = np.linspace(0, math.pi / 2, 60)
    path = np.c_[r * np.sin(t), r * (1 - np.cos(t)), t]
    trace = simulate(path, (0.0, 0.0, 0.0), steps=150)
    radius = np.hypot(trace[:, 0], trace[:, 1] - r)
    assert np.abs(radius[20:] - r).max() < 0.3


def test_reverse_leg_is_driven_backwards():
    fwd = np.c_[np.linspace(0, 4, 17), np.zeros(17), np.zeros(17)]
    back = np.c_[np.linspace(4, 1, 13), np.linspace(0, 0.6, 13), np.zeros(13)]
    path = np.vstack([fwd, back[1:]])
    legs = split_at_cusps(path)
    assert [d for _, d in legs] == [1.0, -1.0]
    assert np.allclose(legs[0][0][-1], legs[1][0][0])
    ctrl = PurePursuit(path)
    assert ctrl.command(np.array([0.5, 0.0, 0.0]))[0] > 0
    assert ctrl.command(np.array([3.9, 0.0, 0.0]))[0] < 0  # past the cusp: reverse
    trace = simulate(path, (0.0, 0.0, 0.0), steps=200)
    assert trace[:, 0].max() > 3.6 and abs(trace[-1, 0] - 1.0) < 0.5


def test_bad_input():
    with pytest.raises(ValueError, match="path"):
        PurePursuit(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="path"):
        PurePursuit(np.full((4, 3), np.nan))
    with pytest.raises(ValueError, match="lookahead_m"):
        PursuitParams(lookahead_m=0.0)
