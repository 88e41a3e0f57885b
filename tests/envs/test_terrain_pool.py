"""The terrain pool and the vectorised env: the same seed gives the same episode whether
the terrain was built for this reset, kept in the pool, or stepped in another process."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import SubprocVecEnv

import marstta  # noqa: F401  (registers MarsTTA-v0)
from marstta.envs.mars_env import MarsTTAEnv

SMALL = {"terrain_size_m": 16.0, "difficulty": "easy", "goal_distance_min_m": 3.0,
         "goal_distance_max_m": 6.0}
ACTIONS = np.array([[1.0, 0.4], [0.8, -0.6], [1.0, 0.0], [-0.5, 1.0]] * 5, np.float32)


def rollout(env, seed, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    states = [obs["state"].copy()]
    for a in ACTIONS:
        obs, reward, term, trunc, info = env.step(a)
        states.append(np.r_[obs["state"], obs["local_map"].ravel(), reward, info["sinkage"]])
        if term or trunc:
            break
    return obs, states


def test_pooled_reset_gives_the_fresh_task_and_episode():
    pooled = MarsTTAEnv(terrain_pool=2, **SMALL)
    for seed in range(6):  # fills the pool and drives on its terrains
        rollout(pooled, seed)
    assert len(pooled._pool) == 2
    kept = set(map(id, pooled._pool.values()))
    for seed in (7, 11):
        world_before = set(map(id, pooled._pool.values()))
        _, states = rollout(pooled, seed)
        assert set(map(id, pooled._pool.values())) == world_before == kept  # reused
        fresh = MarsTTAEnv(terrain_pool=2, **SMALL)
        _, fresh_states = rollout(fresh, seed)
        np.testing.assert_array_equal(pooled.task.start, fresh.task.start)
        np.testing.assert_array_equal(pooled.task.goal, fresh.task.goal)
        assert len(states) == len(fresh_states)
        for a, b in zip(states, fresh_states, strict=True):
            np.testing.assert_array_equal(a, b)
        fresh.close()
    pooled.close()


def test_pool_terrains_are_the_pool_seeds_and_never_fresh_draws():
    env = MarsTTAEnv(terrain_pool=3, **SMALL)
    seeds = set()
    for seed in range(8):
        env.reset(seed=seed)
        seeds.add(env.terrain.seed)
    pool_seeds = {env.config.terrain_pool_seed + k for k in range(3)}
    assert seeds <= pool_seeds and min(pool_seeds) >= 2**31
    fresh = MarsTTAEnv(**SMALL)
    fresh.reset(seed=0)
    assert fresh.terrain.seed < 2**31
    env.close()
    fresh.close()


def test_terrain_seed_option():
    a, b = MarsTTAEnv(terrain_pool=1, **SMALL), MarsTTAEnv(**SMALL)
    a.reset(seed=0, options={"terrain_seed": 5})
    b.reset(seed=0, options={"terrain_seed": 5})
    assert a.terrain.seed == b.terrain.seed == 5
    np.testing.assert_array_equal(a.terrain.height, b.terrain.height)
    np.testing.assert_array_equal(a.task.goal, b.task.goal)
    with pytest.raises(ValueError, match="terrain_seed"):
        b.reset(seed=0, options={"terrain_seed": -1})
    with pytest.raises(ValueError, match="terrain_pool"):
        MarsTTAEnv(terrain_pool=-2)
    a.close()
    b.close()


def single_rollouts(seeds):
    out = []
    for s in seeds:
        env = gym.make("MarsTTA-v0", max_episode_steps=200, **SMALL)
        out.append(rollout(env, s)[1])
        env.close()
    return out


def _vector_states(step, reset, n_steps):
    obs = reset()
    states = [[o.copy()] for o in obs["state"]]
    for a in ACTIONS[:n_steps]:
        obs, reward, done = step(np.tile(a, (2, 1)))
        for i in range(2):
            states[i].append(np.r_[obs["state"][i], obs["local_map"][i].ravel(), float(reward[i])])
    return states


def test_async_vector_env_matches_single_envs():
    seeds = [3, 4]
    expect = single_rollouts(seeds)
    n = min(len(e) for e in expect) - 1  # steps before either episode ends
    venv = gym.make_vec("MarsTTA-v0", num_envs=2, vectorization_mode="async",
                        max_episode_steps=200, **SMALL)

    def step(a):
        obs, reward, term, trunc, _ = venv.step(a)
        return obs, reward, term | trunc

    got = _vector_states(step, lambda: venv.reset(seed=seeds)[0], n)
    venv.close()
    for i in range(2):
        for k in range(1, n + 1):
            np.testing.assert_array_equal(got[i][k], expect[i][k][:-1])


def test_sb3_subproc_vec_env_matches_single_envs():
    seeds = [5, 6]
    expect = single_rollouts(seeds)
    n = min(len(e) for e in expect) - 1
    venv = SubprocVecEnv([lambda: gym.make("marstta:MarsTTA-v0", max_episode_steps=200,
                                           **SMALL)] * 2)

    def reset():
        venv.seed(seeds[0])  # SB3 seeds env i with seed + i at the next reset
        return venv.reset()

    got = _vector_states(lambda a: venv.step(a)[:3], reset, n)
    venv.close()
    for i in range(2):
        for k in range(1, n + 1):
            np.testing.assert_array_equal(got[i][k], expect[i][k][:-1])
