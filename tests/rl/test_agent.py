"""The ``ppo`` benchmark agent and the weights-only policy files it loads."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from rl_helpers import SMALL_ENV
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.assets import asset_path
from marstta.bench.episode import rollout
from marstta.nav.agents import make_agent
from marstta.rl.agent import SHIPPED_POLICY, SHIPPED_WARM_START, make_bc_agent, make_ppo_agent
from marstta.rl.policy import MarsTTAExtractor
from marstta.rl.policy_io import (
    FORMAT,
    PATCH_KEYS,
    ObsNormalizer,
    export_policy,
    load_policy,
)


def test_normaliser_is_vecnormalize_formula():
    norm = ObsNormalizer({"goal": (np.array([1.0, 0.0, 2.0]), np.array([4.0, 1.0, 1.0]))},
                         clip_obs=5.0, epsilon=1e-12)
    out = norm({"goal": np.array([3.0, -9.0, 2.0]), "state": np.arange(3.0)})
    np.testing.assert_allclose(out["goal"], [1.0, -5.0, 0.0])  # (3-1)/2, clipped at -5
    np.testing.assert_array_equal(out["state"], np.arange(3.0))  # no statistics: unchanged
    with pytest.raises(ValueError, match="goal"):
        norm({"state": np.zeros(3)})
    with pytest.raises(ValueError, match="shape"):
        norm({"goal": np.zeros(4)})
    with pytest.raises(ValueError, match="goal"):
        ObsNormalizer({"goal": (np.zeros(3), -np.ones(3))}, 5.0, 1e-8)
    with pytest.raises(ValueError, match="epsilon"):
        ObsNormalizer({}, 5.0, 0.0)


@pytest.fixture(scope="module")
def untrained(tmp_path_factory):
    """An untrained PPO with made-up normalisation statistics, exported."""
    env = gym.make("MarsTTA-v0", **SMALL_ENV)
    venv = VecNormalize(DummyVecEnv([lambda: env]), norm_obs_keys=["state", "goal"])
    rng = np.random.default_rng(0)
    for key, size in (("state", 13), ("goal", 3)):
        venv.obs_rms[key].mean = rng.normal(size=size)
        venv.obs_rms[key].var = rng.uniform(0.5, 3.0, size=size)
    model = PPO("MultiInputPolicy", venv, n_steps=64, seed=0, device="cpu",
                policy_kwargs={"features_extractor_class": MarsTTAExtractor})
    path = export_policy(model, venv, tmp_path_factory.mktemp("pol") / "p.pt", 0.15,
                         {"note": "x"})
    yield model, venv, path
    venv.close()


def test_agent_applies_the_saved_statistics(untrained, small_env):
    model, venv, path = untrained
    agent = make_ppo_agent(path=path)
    assert agent.metadata == {"note": "x"} and agent.gave_up is False
    obs, info = small_env.reset(seed=5)
    agent.reset(small_env, obs, info)
    expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(agent.act(obs, info), expected, atol=1e-6)
    # the statistics matter: the raw observation gives another action
    raw, _ = model.predict(obs, deterministic=True)
    assert not np.allclose(raw, expected, atol=1e-3)
    stats = agent.stats()
    assert stats["replans"] == 0 and stats["planning_time_s"] > 0


def test_stochastic_agent_samples(untrained, small_env):
    _, _, path = untrained
    obs, info = small_env.reset(seed=5)
    agent = make_ppo_agent(path=path, deterministic=False)
    torch.manual_seed(0)
    actions = np.array([agent.act(obs, info) for _ in range(8)])
    assert np.abs(actions).max() <= 1.0 and np.ptp(actions, axis=0).min() > 0


def test_corrupt_policy_files_are_named(untrained, tmp_path):
    _, _, path = untrained
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a torch file at all")
    with pytest.raises(ValueError, match="junk.pt"):
        load_policy(junk)
    with pytest.raises(ValueError, match="no policy file"):
        load_policy(tmp_path / "missing.pt")
    blob = torch.load(path, weights_only=True)
    cases = {"wrong_format": {**blob, "format": "other/9"},
             "missing_key": {k: v for k, v in blob.items() if k != "obs_norm"},
             "bad_algo": {**blob, "algo": "dqn"},
             "bad_weights": {**blob, "state_dict": {k: v[..., :1] for k, v in
                                                    blob["state_dict"].items()}},
             "bad_net_arch": {**blob, "net_arch": {"pi": [3], "vf": [64, 64]}}}
    for name, bad in cases.items():
        torch.save(bad, tmp_path / f"{name}.pt")
        with pytest.raises(ValueError, match=name):
            load_policy(tmp_path / f"{name}.pt")
    assert blob["format"] == FORMAT


def test_agent_checks_its_perception_and_options(untrained, small_env):
    _, _, path = untrained
    with pytest.raises(ValueError, match="perception"):
        make_ppo_agent(perception="lidar", path=path)
    # a navcam agent reads the env's Navcam map patch: the env must perceive with it
    obs, info = small_env.reset(seed=5)
    with pytest.raises(ValueError, match="navcam"):
        make_ppo_agent(perception="navcam", path=path).reset(small_env, obs, info)
    with pytest.raises(ValueError, match="temperature"):
        make_ppo_agent(path=path, temperature=2.0)
    with pytest.raises(ValueError, match="torch_threads"):
        make_ppo_agent(path=path, torch_threads=0)
    agent = make_ppo_agent(path=path)
    with pytest.raises(ValueError, match="local_map"):
        agent.act({"state": np.zeros(13), "goal": np.zeros(3)}, {})
    with pytest.raises(ValueError, match="non-finite"):
        agent.act({"state": np.full(13, np.nan), "goal": np.zeros(3),
                   "local_map": np.zeros((2, 32, 32))}, {})


def test_shipped_policy_loads_and_drives_an_episode():
    """The registered ``ppo`` agent (the shipped weights) through the benchmark rollout."""
    path = asset_path(SHIPPED_POLICY)
    assert path.stat().st_size <= 10 * 2**20
    _, _, meta = load_policy(path)
    assert {"command", "seed", "timesteps", "wall_time_s"} <= set(meta)
    env = gym.make("MarsTTA-v0", max_episode_steps=100, **SMALL_ENV)
    try:
        agent = make_agent("ppo")
        result = rollout(env, agent, seed=900)
    finally:
        env.close()
    assert result["outcome"] in {"success", "rolled_over", "entrapped", "timeout", "left_map"}
    assert 1 <= result["steps"] <= 100 and result["path_length_m"] > 0.0
    assert result["planning_time_s"] > 0.0 and result["replans"] == 0


def test_bc_agent_is_the_shipped_policys_warm_start():
    """``ppo_bc`` is the clone PPO started from: same run, fewer steps, before any PPO."""
    _, _, final = load_policy(asset_path(SHIPPED_POLICY))
    _, _, warm = load_policy(asset_path(SHIPPED_WARM_START))
    assert warm["warm_start"] and warm["seed"] == final["seed"]
    assert warm["command"] == final["command"].split(" && ")[0]
    trained_on = {k: v for k, v in warm.items() if k not in PATCH_KEYS}
    assert make_agent("ppo_bc").metadata == trained_on
    with pytest.raises(ValueError, match="ppo_bc"):
        make_bc_agent(path="elsewhere.pt")


def test_agent_cuts_its_own_patch_when_the_env_cuts_another(untrained, tmp_path):
    """A policy trained on 0.3 m cells, in an env that cuts 0.15 m cells, acts as it does
    in an env that cuts its 0.3 m cells."""
    model, venv, _ = untrained
    path = export_policy(model, venv, tmp_path / "coarse.pt", 0.3)
    agent = make_ppo_agent(path=path)
    env = gym.make("MarsTTA-v0", **SMALL_ENV)
    coarse = gym.make("MarsTTA-v0", map_patch_resolution_m=0.3, **SMALL_ENV)
    obs, info = env.reset(seed=2)
    obs_coarse, _ = coarse.reset(seed=2)
    assert not np.array_equal(obs["local_map"], obs_coarse["local_map"])
    agent.reset(env, obs, info)
    for _ in range(5):
        expected, _ = model.predict(venv.normalize_obs(obs_coarse), deterministic=True)
        action = agent.act(obs, info)
        np.testing.assert_allclose(action, expected, atol=1e-6)
        obs, _, _, _, info = env.step(action)
        obs_coarse, *_ = coarse.step(action)
    env.close()
    coarse.close()


#: The wide view of the tests: 16 cells of 0.8 m.
WIDE = {"wide_map_cells": 16, "wide_map_resolution_m": 0.8}


def test_shipped_policy_ignores_a_wide_map():
    """The shipped policy (format 3, the 32-cell patch alone) drives an env that also
    cuts a ``wide_map`` exactly as it drives one that does not."""
    agent = make_ppo_agent()
    assert agent._patch_specs.keys() == {"local_map"}
    envs = [gym.make("MarsTTA-v0", **SMALL_ENV, **extra) for extra in ({}, WIDE)]
    actions = []
    for env in envs:
        obs, info = env.reset(seed=3)
        agent.reset(env, obs, info)
        run = []
        for _ in range(8):
            run.append(agent.act(obs, info))
            obs, _, _, _, info = env.step(run[-1])
        actions.append(np.array(run))
        env.close()
    assert "wide_map" in obs
    np.testing.assert_array_equal(actions[0], actions[1])



def test_wide_view_ppo_trains_exports_and_drives(tmp_path):
    """A short PPO run on the wide view with the extractor; its exported policy in an env
    without the wide map (the agent cuts it) acts as the model does on the env's own."""
    env = gym.make("MarsTTA-v0", max_episode_steps=50, **SMALL_ENV, **WIDE)
    venv = VecNormalize(DummyVecEnv([lambda: env]), norm_obs_keys=["state"])
    model = PPO("MultiInputPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, seed=0,
                device="cpu", policy_kwargs={"features_extractor_class": MarsTTAExtractor,
                                             "features_extractor_kwargs": {"map_features": 32}})
    model.learn(256)
    assert model.num_timesteps == 256
    assert model.policy.features_extractor.features_dim == 2 * 32 + 64
    with pytest.raises(ValueError, match="wide_map_resolution_m"):
        export_policy(model, venv, tmp_path / "no.pt", 0.15)
    path = export_policy(model, venv, tmp_path / "wide.pt", 0.15,
                         wide_map_resolution_m=WIDE["wide_map_resolution_m"])
    _, _, meta = load_policy(path)
    assert (meta["wide_map_cells"], meta["wide_map_resolution_m"]) == (16, 0.8)
    agent = make_ppo_agent(path=path)
    narrow = gym.make("MarsTTA-v0", **SMALL_ENV)
    wide = gym.make("MarsTTA-v0", **SMALL_ENV, **WIDE)
    obs, info = narrow.reset(seed=4)
    obs_wide, _ = wide.reset(seed=4)
    assert "wide_map" not in obs
    agent.reset(narrow, obs, info)
    for _ in range(5):
        expected, _ = model.predict(venv.normalize_obs(obs_wide), deterministic=True)
        action = agent.act(obs, info)
        np.testing.assert_allclose(action, expected, atol=1e-6)
        obs, _, _, _, info = narrow.step(action)
        obs_wide, *_ = wide.step(action)
    narrow.close()
    wide.close()
    venv.close()
