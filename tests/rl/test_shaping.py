"""The training-only goal shaping: its potential and the wrapper that adds its differences."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rl_helpers import SMALL_ENV

from marstta.rl.shaping import GoalShapingWrapper, ShapingParams, goal_potential


def test_potential_of_known_goals():
    p = ShapingParams(distance_weight=0.5, bearing_weight_m=2.0)
    assert goal_potential(np.array([3.0, 0.0, 3.0]), p) == pytest.approx(-1.5)  # dead ahead
    assert goal_potential(np.array([0.0, 4.0, 4.0]), p) == pytest.approx(-2.0 - math.pi)
    assert goal_potential(np.array([0.0, -4.0, 4.0]), p) == pytest.approx(-2.0 - math.pi)
    assert goal_potential(np.array([-1.0, 1e-9, 1.0]), p) == pytest.approx(-0.5 - 2 * math.pi)


@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(0, 3), st.floats(0, 3))
def test_potential_is_mirror_symmetric_and_falls_with_bearing(fwd, left, wd, wb):
    p = ShapingParams(wd, wb)
    d = math.hypot(fwd, left)
    phi = goal_potential(np.array([fwd, left, d]), p)
    assert phi == pytest.approx(goal_potential(np.array([fwd, -left, d]), p))
    assert phi <= goal_potential(np.array([d, 0.0, d]), p) + 1e-9  # pointing at it is best


def _episode(env, seed: int, steps: int):
    obs, _ = env.reset(seed=seed)
    phis, added, rewards = [goal_potential(obs["goal"], env.params)], [], []
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        phis.append(goal_potential(obs["goal"], env.params))
        added.append(info["shaping_reward"])
        rewards.append(r)
        if terminated or truncated:
            break
    return np.array(phis), np.array(added), np.array(rewards)


def test_added_reward_telescopes_to_the_potential_difference():
    params = ShapingParams(distance_weight=1.0, bearing_weight_m=2.0)
    shaped = GoalShapingWrapper(gym.make("MarsTTA-v0", max_episode_steps=30, **SMALL_ENV), params)
    plain = gym.make("MarsTTA-v0", max_episode_steps=30, **SMALL_ENV)
    phis, added, rewards = _episode(shaped, 5, 30)
    plain.reset(seed=5)
    rng = np.random.default_rng(5)
    base = [plain.step(rng.uniform(-1, 1, 2).astype(np.float32))[1] for _ in range(len(added))]
    shaped.close()
    plain.close()
    np.testing.assert_allclose(added, np.diff(phis), atol=1e-9)
    assert added.sum() == pytest.approx(phis[-1] - phis[0])
    assert np.abs(added).max() > 0  # the rover moved: the potential changed
    np.testing.assert_allclose(rewards, np.array(base) + added, atol=1e-9)  # env reward kept


def test_zero_weights_leave_the_reward_alone(small_env):
    env = GoalShapingWrapper(small_env, ShapingParams(0.0, 0.0))
    _, added, _ = _episode(env, 2, 10)
    assert np.all(added == 0.0)


def test_bad_shaping_settings_are_named(small_env):
    with pytest.raises(ValueError, match="bearing_weight_m"):
        ShapingParams(bearing_weight_m=-1.0)
    with pytest.raises(ValueError, match="distance_weight"):
        ShapingParams(distance_weight=float("nan"))
    with pytest.raises(ValueError, match="ShapingParams"):
        GoalShapingWrapper(small_env, {"bearing_weight_m": 1.0})
