"""The behaviour-cloning warm start: the teacher's demonstrations and the fit of the policy."""

from __future__ import annotations

import functools
import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from rl_helpers import SMALL_ENV
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.bench.episode import rollout
from marstta.core.rover import RoverSpec
from marstta.nav.agents import make_agent, steer_toward
from marstta.rl.imitation import (
    clone,
    collect_demonstrations,
    demonstrations,
    discounted_returns,
    warm_start,
)
from marstta.rl.policy import MarsTTAExtractor
from marstta.rl.train import NORM_OBS_KEYS


def small_env(max_steps: int = 40, **kwargs) -> gym.Env:
    return gym.make("marstta:MarsTTA-v0", max_episode_steps=max_steps, **{**SMALL_ENV, **kwargs})


def test_discounted_returns_restart_at_episode_ends():
    rewards = np.array([[1.0, 0.0], [2.0, 1.0], [3.0, 1.0]])
    dones = np.array([[0, 0], [1, 0], [0, 1]], float)
    np.testing.assert_allclose(discounted_returns(rewards, dones, 0.5),
                               [[2.0, 0.75], [2.0, 1.5], [3.0, 1.0]])


def test_demonstrations_label_the_teachers_noise_free_actions():
    demos = demonstrations(small_env, "straight", 100, noise_std=0.3, seed=0)
    assert len(demos) == 100 and demos.obs["local_map"].shape == (100, 2, 32, 32)
    goal = demos.obs["goal"]
    # the straight agent: full speed, steering toward the goal's bearing
    expect = steer_toward(np.arctan2(goal[:, 1], goal[:, 0]), RoverSpec())
    np.testing.assert_allclose(demos.actions[:, 0], 1.0)
    np.testing.assert_allclose(demos.actions[:, 1], expect, atol=1e-3)
    assert demos.dones.any()  # 40-step episodes: the demonstrations span several
    # the executed actions were noisy: the steering does not follow the noise-free law's
    # own trajectory, so the goal bearing keeps moving off zero
    assert np.abs(np.diff(demos.actions[:, 1])).mean() > 0.01


def test_planner_demonstrations_replay_the_benchmark_rollout():
    """Without noise, the hybrid_gep teacher's demonstration is the benchmark's episode of
    that agent on the same seed: same actions, same end."""
    demos = demonstrations(functools.partial(small_env, 60), "hybrid_gep", 60, seed=3)
    end = int(np.flatnonzero(demos.dones)[0]) + 1 if demos.dones.any() else len(demos)
    env = small_env(60)
    agent = make_agent("hybrid_gep")
    actions = []
    original = agent.act

    def act(obs, info):
        a = original(obs, info)
        actions.append(np.asarray(a, np.float32))
        return a

    agent.act = act
    rollout(env, agent, seed=3)
    env.close()
    np.testing.assert_array_equal(np.array(actions[:end]), demos.actions[:end])
    assert np.abs(demos.actions[:end, 0]).min() < 1.0 or end < 60  # a planner, not straight


def test_collect_demonstrations_splits_over_workers():
    demos = collect_demonstrations(small_env, "straight", 30, seed=5, workers=2)
    assert len(demos) == 30
    first = demonstrations(small_env, "straight", 15, seed=5)
    np.testing.assert_array_equal(demos.obs["state"][:15], first.obs["state"])


def test_warm_start_fits_the_mean_action_and_keeps_the_exploration():
    venv = VecNormalize(DummyVecEnv([small_env]), norm_obs_keys=list(NORM_OBS_KEYS))
    model = PPO("MultiInputPolicy", venv, n_steps=64, batch_size=32, seed=1, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor,
                               "log_std_init": -0.5})
    log_std = model.policy.log_std.detach().clone()
    demos = demonstrations(small_env, "straight", 120, seed=1)
    mse = warm_start(model, demos, epochs=30)
    # the fit over the states the teacher visited: steering error a small fraction of the
    # best constant steering's, steering correlated with the teacher's, full speed
    mean, _ = model.predict(venv.normalize_obs(demos.obs), deterministic=True)
    teacher = demos.actions
    assert np.mean((mean[:, 1] - teacher[:, 1]) ** 2) < 0.1 * np.var(teacher[:, 1])
    assert np.corrcoef(mean[:, 1], teacher[:, 1])[0, 1] > 0.9
    assert np.mean(np.abs(mean[:, 0] - teacher[:, 0])) < 0.1
    # held-out tasks: the clone drives at the teacher's full speed instead of dithering
    held_out = demonstrations(small_env, "straight", 80, seed=100)
    mean, _ = model.predict(venv.normalize_obs(held_out.obs), deterministic=True)
    assert np.mean(np.abs(mean[:, 0] - 1.0)) < 0.2
    venv.close()
    assert mse < 0.05
    assert torch.equal(model.policy.log_std.detach(), log_std)
    assert venv.obs_rms["state"].count > 100  # the teacher's steps fed the statistics


def test_clone_fits_the_value_to_the_teacher_returns():
    venv = VecNormalize(DummyVecEnv([small_env]), norm_obs_keys=list(NORM_OBS_KEYS))
    model = PPO("MultiInputPolicy", venv, n_steps=64, seed=2, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor})
    demos = demonstrations(small_env, "straight", 100, noise_std=0.3, seed=0)
    venv.close()
    returns = discounted_returns(demos.rewards[:, None], demos.dones[:, None].astype(float),
                                 0.9)[:, 0]
    obs = venv.normalize_obs(demos.obs)

    def value_error() -> float:
        with torch.no_grad():
            values = model.policy.predict_values(model.policy.obs_to_tensor(obs)[0])[:, 0]
        return float(torch.mean((values - torch.as_tensor(returns)) ** 2))

    before = value_error()
    clone(model, obs, demos.actions, returns, epochs=40, batch_size=50)
    assert value_error() < 0.5 * before
    assert math.isfinite(before)


def test_warm_start_needs_vecnormalize():
    env = small_env()
    model = PPO("MultiInputPolicy", DummyVecEnv([lambda: env]), n_steps=64, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor})
    demos = demonstrations(small_env, "straight", 5)
    with pytest.raises(ValueError, match="VecNormalize"):
        warm_start(model, demos, 1)
    with pytest.raises(ValueError, match="unknown agent"):
        demonstrations(small_env, "no_such_agent", 5)
