"""RL Zoo and Ray RLlib compatibility: the hyperparameter module and the RLlib example."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from rl_helpers import SMALL_ENV
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.rl.rllib_example import make_flat_env
from marstta.rl.zoo_hyperparams import hyperparams

#: Keys RL Zoo consumes itself (the rest go to the algorithm).
ZOO_KEYS = ("n_timesteps", "n_envs", "normalize", "policy")


#: The env's observation options: the default, and the wide view added.
VIEWS = {"default": {}, "wide": {"wide_map_cells": 16}}


@pytest.mark.parametrize("view", VIEWS)
def test_zoo_hyperparameters_build_and_step_a_ppo(view):
    hp = hyperparams["MarsTTA-v0"]
    normalize = eval(hp["normalize"], {})  # RL Zoo evaluates this string the same way
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("MarsTTA-v0", max_episode_steps=20,
                                                      **SMALL_ENV, **VIEWS[view])]),
                        **normalize)
    kwargs = {k: v for k, v in hp.items() if k not in ZOO_KEYS}
    model = PPO(hp["policy"], venv, device="cpu", **{**kwargs, "n_steps": 64, "batch_size": 32})
    model.learn(64)
    assert model.num_timesteps == 64
    venv.close()


def test_zoo_trains(tmp_path):
    # rl_zoo3 is in the test extra: a missing package fails here instead of skipping
    import rl_zoo3.train  # noqa: F401

    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "MarsTTA-v0",
           "--gym-packages", "marstta", "--conf-file", "marstta.rl.zoo_hyperparams",
           "-n", "128", "--eval-freq", "-1", "--log-folder", str(tmp_path),
           "--env-kwargs", "terrain_size_m:16.0", "difficulty:'easy'",
           "--hyperparams", "n_envs:1", "n_steps:64", "batch_size:32"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    assert list(Path(tmp_path).glob("ppo/MarsTTA-v0_*/MarsTTA-v0.zip"))


@pytest.mark.parametrize("view", VIEWS)
def test_rllib_env_creator_flattens_the_observation(view):
    env = make_flat_env({**SMALL_ENV, "max_episode_steps": 5, **VIEWS[view]})
    obs, _ = env.reset(seed=0)
    wide = 2 * 16 * 16 if view == "wide" else 0
    assert obs.shape == (13 + 3 + 2 * 32 * 32 + wide,) and np.isfinite(obs).all()
    steps = 0
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
        done = terminated or truncated
    assert steps <= 5
    env.close()


def test_rllib_ppo_runs_one_iteration():
    from marstta.rl.rllib_example import run_example  # ray[rllib] is in the test extra

    result = run_example(iterations=1, batch_size=64,
                         env_config={**SMALL_ENV, "max_episode_steps": 50})
    assert result["training_iteration"] == 1
    assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 64
