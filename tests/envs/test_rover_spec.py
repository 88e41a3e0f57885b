"""One RoverSpec: a turning radius set once reaches the env, the planner and the follower."""

from __future__ import annotations

import math

import numpy as np
import pytest
from families import Family, perturbed, yaw_offsets
from test_env_terrains import flat

from marstta.core.rover import RoverSpec
from marstta.envs.mars_env import MarsTTAEnv
from marstta.envs.soil_trials import circle_radius
from marstta.nav import make_agent
from marstta.planners.margins import PlanningMargins

WIDE = RoverSpec(min_turn_radius_m=7.0)  # the default rover turns on 5 m


@pytest.fixture(scope="module")
def env():
    e = MarsTTAEnv(rover=WIDE)
    yield e
    e.close()


def test_the_env_turns_on_the_spec_radius(env):
    """Full lock drives the spec's 7 m circle within 3 %, from every start of a start-yaw
    family. Pass rate: 20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``,
    2026-12-22)."""
    assert env.rover is WIDE

    def circle(dyaw):
        obs, _ = env.reset(seed=0, options={"terrain": flat(20.0),
                                            "start": perturbed((10.0, 3.0, 0.0), dyaw),
                                            "goal": (1.0, 1.0)})
        xy = [obs["state"][:2].copy()]
        for _ in range(120):
            obs, *_ = env.step(np.array([1.0, 1.0], np.float32))  # full lock, left
            xy.append(obs["state"][:2].copy())
        return circle_radius(np.array(xy))

    def check(radius):
        assert radius == pytest.approx(WIDE.min_turn_radius_m, rel=0.03), radius
    Family.run("the wide rover's full lock", yaw_offsets(3), circle).require(check)


def test_the_planner_and_the_follower_use_the_spec_radius(env):
    # a quarter circle of the wide rover's radius joins start and goal
    obs, info = env.reset(seed=0, options={"terrain": flat(20.0), "start": (4.0, 3.0, 0.0),
                                           "goal": (11.0, 10.0)})
    nav = make_agent("hybrid_gep", margins=PlanningMargins(steer_reserve=0.0))  # plans at R_mr
    nav.reset(env, obs, info)
    path = nav.path
    assert path is not None
    ds = np.hypot(*np.diff(path[:, :2], axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(path[:, 2]))))
    keep = ds > 1e-6
    assert (turn[keep] / ds[keep]).max() <= 1.001 / WIDE.min_turn_radius_m  # planner: R = 7
    assert abs(np.angle(np.exp(1j * (path[-1, 2] - path[0, 2])))) > math.radians(60)
    # the follower maps the 7 m arc to full lock; one that assumed 5 m would ask for
    # atan(L / 7) / atan(L / 5) = 0.72 of it
    steer = float(nav.act(obs, info)[1])
    assert steer > 0.95
    # with the default steering reserve the plan curves at most 0.8 / R_mr
    reserved = make_agent("hybrid_gep")
    reserved.reset(env, obs, info)
    ds = np.hypot(*np.diff(reserved.path[:, :2], axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(reserved.path[:, 2]))))
    keep = ds > 1e-6
    reserve = reserved.params.margins.steer_reserve
    assert (turn[keep] / ds[keep]).max() <= 1.001 * (1 - reserve) / 7.0
