"""A short training run learns to read the map: on a fixed two-choice task (drift sand over
one half of the lane ahead, the side drawn per episode) the trained policy passes the sand
band on the free side far more often than the untrained policy and the map-blind
straight-to-goal controller."""

from __future__ import annotations

from functools import cache

import gymnasium as gym
import numpy as np
from rl_helpers import SMALL_ENV  # noqa: F401  (registers MarsTTA-v0)
from scipy.stats import fisher_exact
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from marstta.core.classes import TerrainClass
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.envs.terrain import Terrain
from marstta.nav.agents import make_agent
from marstta.rl.imitation import demonstrations, warm_start
from marstta.rl.policy import MarsTTAExtractor
from marstta.rl.train import NORM_OBS_KEYS

RES = 0.05
SIZE = (16.0, 12.0)  # x, y (m)
START, GOAL = (1.0, 6.0, 0.0), (12.0, 6.0)
SAND_X = (6.0, 9.5)  # the sand band along x (m)
#: the sand covers the lane from this far past the centre line to the map's edge
OVERLAP_M = 0.3
#: past the sand band (m along x)
PASSED_X = SAND_X[1] + 0.5
PATCH_M = 0.3  # 32 cells of 0.3 m: the policy sees 4.8 m ahead
EPISODE_STEPS = 260


@cache
def fork(side: int) -> Terrain:
    """Flat soil with drift sand over the half of the lane on ``side`` (+1 left, -1
    right) within ``SAND_X``, from ``OVERLAP_M`` past the centre line."""
    ny, nx = int(SIZE[1] / RES), int(SIZE[0] / RES)
    x = (np.arange(nx) + 0.5) * RES
    y = (np.arange(ny) + 0.5) * RES
    labels = np.full((ny, nx), TerrainClass.SOIL, np.uint8)
    across = side * (y - START[1]) > -OVERLAP_M
    labels[np.ix_(across, (x > SAND_X[0]) & (x < SAND_X[1]))] = TerrainClass.SAND
    return Terrain(height=np.zeros((ny, nx)), labels=labels, resolution=RES,
                   metadata={SAND_KINDS_KEY: "drift"})


class TwoChoice(gym.Wrapper):
    """Each reset: the sand on a side drawn from the reset's seed (else the running
    generator), the fixed start and goal; truncated once past the sand band."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._rng = np.random.default_rng(0)
        self.side = 1

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.side = 1 if self._rng.random() < 0.5 else -1
        return self.env.reset(seed=seed, options={"terrain": fork(self.side),
                                                  "start": START, "goal": GOAL})

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        # the choice is made once the sand band is behind: the episode ends there
        return obs, reward, terminated, truncated or bool(obs["state"][0] > PASSED_X), info


def two_choice_env() -> gym.Env:
    env = gym.make("MarsTTA-v0", max_episode_steps=EPISODE_STEPS, edge_margin_m=1.0,
                   map_patch_resolution_m=PATCH_M)
    return TwoChoice(env)


def passes_clear(act, seeds) -> int:
    """Episodes (of ``seeds``) in which the rover gets past the sand band with no wheel
    ever on sand; ``act(env, obs, info)`` gives the actions."""
    env = two_choice_env()
    clear = 0
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        touched = False
        for _ in range(EPISODE_STEPS):
            obs, _, term, trunc, info = env.step(act(env, obs, info))
            touched |= bool(np.any(info["wheel_classes"] == TerrainClass.SAND))
            if touched or term or trunc:
                break
        clear += int(not touched and obs["state"][0] > PASSED_X)
    env.close()
    return clear


def policy_actor(model: PPO, venv: VecNormalize):
    return lambda env, obs, info: model.predict(venv.normalize_obs(obs), deterministic=True)[0]


def straight_actor():
    agents = {}

    def act(env, obs, info):
        if env not in agents or info.get("sim_time", 1.0) == 0.0:
            agents[env] = make_agent("straight")
            agents[env].reset(env, obs, info)
        return agents[env].act(obs, info)

    return act


def test_a_short_training_run_learns_to_avoid_the_sand_it_sees():
    venv = VecNormalize(DummyVecEnv([two_choice_env]), norm_obs_keys=list(NORM_OBS_KEYS))
    kwargs = dict(n_steps=256, batch_size=128, n_epochs=4, learning_rate=5e-5, seed=0,
                  device="cpu", policy_kwargs={"features_extractor_class": MarsTTAExtractor,
                                               "log_std_init": -1.0})
    untrained = PPO("MultiInputPolicy", venv, **kwargs)
    model = PPO("MultiInputPolicy", venv, **kwargs)
    # the training run: a warm start cloned from the TTA-GEP planner, then PPO
    demos = demonstrations(two_choice_env, "hybrid_gep", 4000, noise_std=0.3, seed=1)
    warm_start(model, demos, epochs=40)
    model.learn(1024)
    seeds = range(1000, 1024)  # held-out draws of the sand's side
    trained = passes_clear(policy_actor(model, venv), seeds)
    before = passes_clear(policy_actor(untrained, venv), seeds)
    blind = passes_clear(straight_actor(), seeds)
    venv.close()
    n = len(seeds)
    print(f"passes clear of the sand: trained {trained}/{n}, untrained {before}/{n}, "
          f"straight {blind}/{n}")
    for other in (before, blind):
        # one-sided Fisher exact test: the trained policy avoids the sand more often
        _, p = fisher_exact([[trained, n - trained], [other, n - other]], alternative="greater")
        assert p < 0.01, (trained, other, p)
