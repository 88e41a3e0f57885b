"""The behaviour-cloning warm start: the teacher's control law and the fit of the policy."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from rl_helpers import SMALL_ENV
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.core.rover import RoverSpec
from marstta.nav.agents import make_agent
from marstta.rl.imitation import (
    clone,
    discounted_returns,
    goal_seeking_action,
    teacher_rollouts,
    warm_start,
)
from marstta.rl.policy import MarsTTAExtractor
from marstta.rl.train import NORM_OBS_KEYS


def test_teacher_steers_toward_the_bearing_at_full_speed():
    b = 0.25 * RoverSpec().max_steer_rad
    goal = np.array([[5.0, 0.0, 5.0], [0.0, 3.0, 3.0], [0.0, -3.0, 3.0],
                     [math.cos(b), math.sin(b), 1.0]])
    np.testing.assert_allclose(goal_seeking_action(goal),
                               [[1, 0], [1, 1], [1, -1], [1, 0.5]], atol=1e-6)


def test_discounted_returns_restart_at_episode_ends():
    rewards = np.array([[1.0, 0.0], [2.0, 1.0], [3.0, 1.0]])
    dones = np.array([[0, 0], [1, 0], [0, 1]], float)
    np.testing.assert_allclose(discounted_returns(rewards, dones, 0.5),
                               [[2.0, 0.75], [2.0, 1.5], [3.0, 1.0]])


def test_teacher_is_the_straight_agent(small_env):
    obs, info = small_env.reset(seed=4)
    agent = make_agent("straight")
    agent.reset(small_env, obs, info)
    for _ in range(15):
        action = agent.act(obs, info)
        np.testing.assert_allclose(goal_seeking_action(obs["goal"])[0], action, atol=1e-4)
        obs, _, terminated, truncated, info = small_env.step(np.array([1.0, 0.6], np.float32))
        if terminated or truncated:
            break


def test_warm_start_fits_the_mean_action_and_keeps_the_exploration():
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("MarsTTA-v0", max_episode_steps=40,
                                                      **SMALL_ENV)]),
                        norm_obs_keys=list(NORM_OBS_KEYS))
    model = PPO("MultiInputPolicy", venv, n_steps=64, batch_size=32, seed=1, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor,
                               "log_std_init": -0.5})
    log_std = model.policy.log_std.detach().clone()
    mse = warm_start(model, n_steps=120, epochs=30)

    def teacher_states(seed: int, n_envs: int, n_steps: int):
        """The teacher's raw observations and actions in fresh envs seeded from ``seed``."""
        twin = VecNormalize(DummyVecEnv([lambda: gym.make("MarsTTA-v0", max_episode_steps=40,
                                                          **SMALL_ENV)] * n_envs),
                            norm_obs_keys=list(NORM_OBS_KEYS))
        twin.seed(seed)
        raw, actions, _ = teacher_rollouts(twin, n_steps, model.gamma)
        twin.close()
        mean, _ = model.predict(venv.normalize_obs(raw), deterministic=True)
        return mean, actions

    # the fit, over the 120 states the teacher visited in training (replayed: same seed, same
    # steps), not at one state: steering error a small fraction of the best constant
    # steering's (the teacher's variance; measured 0.005 of it, the untrained policy 1.4),
    # steering correlated with the teacher's (0.998; untrained 0.27), full speed (|1 - speed|
    # 0.006 on average; untrained 1.0)
    mean, teacher = teacher_states(seed=1, n_envs=1, n_steps=120)
    assert np.mean((mean[:, 1] - teacher[:, 1]) ** 2) < 0.1 * np.var(teacher[:, 1])
    assert np.corrcoef(mean[:, 1], teacher[:, 1])[0, 1] > 0.9
    assert np.mean(np.abs(mean[:, 0] - teacher[:, 0])) < 0.1
    # on held-out tasks (4 other seeds, 160 teacher states) the clone drives at the teacher's
    # full speed (|1 - speed| 0.005 on average; untrained 1.0) instead of dithering in place;
    # its steering there is not checked: 120 steps of one env do not teach it on other
    # terrains (its error there is 0.93 of the best constant steering's, more with other seeds)
    mean, teacher = teacher_states(seed=100, n_envs=4, n_steps=40)
    assert np.mean(np.abs(mean[:, 0] - teacher[:, 0])) < 0.2
    venv.close()
    assert mse < 0.05
    assert torch.equal(model.policy.log_std.detach(), log_std)
    assert venv.obs_rms["state"].count > 100  # the teacher's steps fed the statistics


def test_clone_fits_the_value_to_the_teacher_returns():
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("MarsTTA-v0", max_episode_steps=40,
                                                      **SMALL_ENV)]),
                        norm_obs_keys=list(NORM_OBS_KEYS))
    model = PPO("MultiInputPolicy", venv, n_steps=64, seed=2, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor})
    raw, actions, returns = teacher_rollouts(venv, 100, gamma=0.9, noise_std=0.3,
                                             rng=np.random.default_rng(0))
    venv.close()
    obs = venv.normalize_obs(raw)
    assert len(actions) == len(returns) == 100 and raw["local_map"].shape == (100, 2, 32, 32)
    # the labels are the teacher's noise-free actions, whatever noise was executed
    np.testing.assert_array_equal(actions, goal_seeking_action(raw["goal"]))

    def value_error() -> float:
        with torch.no_grad():
            values = model.policy.predict_values(model.policy.obs_to_tensor(obs)[0])[:, 0]
        return float(torch.mean((values - torch.as_tensor(returns)) ** 2))

    before = value_error()
    clone(model, obs, actions, returns, epochs=40, batch_size=50)
    assert value_error() < 0.5 * before


def test_warm_start_needs_vecnormalize(small_env):
    model = PPO("MultiInputPolicy", DummyVecEnv([lambda: small_env]), n_steps=64, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor})
    with pytest.raises(ValueError, match="VecNormalize"):
        warm_start(model, 10, 1)
