"""A short training run: trains, saves, reloads, evaluates, resumes, exports."""

from __future__ import annotations

import csv
import json
import shutil
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import torch
from rl_helpers import SMALL_ENV
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.rl.agent import make_ppo_agent
from marstta.rl.curriculum import CurriculumParams, CurriculumStage
from marstta.rl.train import INFO_KEYWORDS, TrainConfig, make_train_env, train

STAGES = (CurriculumStage("easy", 2.0, 4.0), CurriculumStage("easy", 3.0, 5.0))
#: A run of a few thousand steps: small terrains, short episodes, one eval seed.
QUICK = TrainConfig(
    total_timesteps=2048, seed=3, n_envs=1, subprocess=False, terrain_size_m=16.0,
    max_episode_steps=80, episodes_per_terrain=4, n_steps=512, batch_size=128, n_epochs=2,
    eval_seeds=(800,), eval_stage=CurriculumStage("easy", 2.0, 4.0), eval_max_episode_steps=40,
    eval_every_steps=1024, checkpoint_every_s=3600.0, warm_start_steps=128, warm_start_epochs=2,
    curriculum=CurriculumParams(STAGES, success_to_advance=0.0, window=1))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ppo")
    model = train(QUICK, out, metadata={"command": "test"})
    return out, model


def _eval_env(out) -> VecNormalize:
    venv = DummyVecEnv([lambda: Monitor(gym.make("MarsTTA-v0", max_episode_steps=40,
                                                 **SMALL_ENV))])
    venv = VecNormalize.load(str(out / "checkpoints" / "vecnormalize.pkl"), venv)
    venv.training, venv.norm_reward = False, False
    return venv


def test_run_saves_reloads_and_evaluates(run):
    out, model = run
    assert model.num_timesteps >= QUICK.total_timesteps
    for name in ("model.zip", "vecnormalize.pkl", "policy.pt", "state.json"):
        assert (out / "checkpoints" / name).is_file()
    assert (out / "best" / "policy.pt").is_file()
    evals = np.load(out / "eval" / "evaluations.npz")
    assert evals["timesteps"].tolist() == [1024, 2048]
    venv = _eval_env(out)
    reloaded = PPO.load(out / "checkpoints" / "model.zip", env=venv, device="cpu")
    for a, b in zip(model.policy.parameters(), reloaded.policy.parameters(), strict=True):
        assert torch.equal(a, b)
    rewards, lengths = evaluate_policy(reloaded, venv, n_eval_episodes=2,
                                       return_episode_rewards=True)
    venv.close()
    assert len(rewards) == 2 and np.isfinite(rewards).all()
    assert all(1 <= n <= 40 for n in lengths)


def test_monitor_records_the_safety_counts_and_curriculum_moves_on(run):
    out, _ = run
    with open(out / "logs" / "monitor_0.monitor.csv") as f:
        next(f)  # the JSON header line
        rows = list(csv.DictReader(f))
    assert rows and set(INFO_KEYWORDS) <= set(rows[0])
    # the teacher's warm-start episodes are monitored too
    assert sum(int(r["l"]) for r in rows) <= QUICK.total_timesteps + QUICK.warm_start_steps
    state = json.loads((out / "checkpoints" / "state.json").read_text())
    assert state["curriculum_stage"] == 1  # success_to_advance 0: moves on after 1 episode
    assert state["timesteps"] == QUICK.total_timesteps and state["command"] == "test"


def test_exported_policy_acts_like_the_model(run):
    out, model = run
    agent = make_ppo_agent(path=out / "checkpoints" / "policy.pt")
    vec_norm = model.get_vec_normalize_env()
    env = gym.make("MarsTTA-v0", max_episode_steps=40, **SMALL_ENV)
    obs, info = env.reset(seed=11)
    agent.reset(env, obs, info)
    for _ in range(5):
        action = agent.act(obs, info)
        expected, _ = model.predict(vec_norm.normalize_obs(obs), deterministic=True)
        np.testing.assert_allclose(action, expected, atol=1e-5)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    env.close()


def test_resume_continues_the_count(run, tmp_path):
    out, model = run
    shutil.copytree(out, tmp_path / "again")
    more = train(replace(QUICK, total_timesteps=QUICK.total_timesteps + 512), tmp_path / "again",
                 resume=True)
    assert more.num_timesteps == QUICK.total_timesteps + 512
    state = json.loads((tmp_path / "again" / "checkpoints" / "state.json").read_text())
    first = json.loads((out / "checkpoints" / "state.json").read_text())
    assert state["timesteps"] == QUICK.total_timesteps + 512
    assert state["wall_time_s"] > first["wall_time_s"]
    assert state["curriculum_stage"] == 1 and state["command"] == "test"
    # the normalisation statistics carried over and kept updating
    assert more.get_vec_normalize_env().obs_rms["state"].count > \
        model.get_vec_normalize_env().obs_rms["state"].count


def test_bad_training_settings_are_named():
    with pytest.raises(ValueError, match="algo"):
        TrainConfig(algo="dqn")
    with pytest.raises(ValueError, match="n_envs"):
        TrainConfig(n_envs=0)
    with pytest.raises(ValueError, match="max_speed"):
        TrainConfig(env_kwargs={"rover": {"max_speed_mps": -1.0}})
    with pytest.raises(ValueError, match="unknown"):
        TrainConfig(env_kwargs={"warp_drive": True})


def test_geodesic_reward_wraps_the_training_env():
    env = make_train_env(replace(QUICK, geodesic_reward=True), STAGES[0], None)
    _, info = env.reset(seed=1)
    assert info["geodesic_distance"] >= info["goal_distance"] - 0.1
    *_, info = env.step(np.array([1.0, 0.0], np.float32))
    assert np.isfinite(info["geodesic_reward"])
    env.close()
    with pytest.raises(ValueError, match="geodesic_reward"):
        TrainConfig(geodesic_reward="yes")
