"""Warm start of a PPO policy by behaviour cloning a benchmark agent.

A PPO policy that starts from random weights drives with a mean speed of zero: it dithers
in place (no goal reached in the first 20 000 steps of the runs in ``docs/rl.md``).
:func:`collect_demonstrations` rolls a teacher, any agent of :mod:`marstta.nav.agents`
(``hybrid_gep``, the TTA-GEP planner, or ``straight``, the goal-seeking controller), in
training envs, with Gaussian noise on the actions it executes (not on the ones it is
cloned on: DART, Laskey et al. 2017) so that the data also covers the states off its own
track that the clone will drift into; a planner teacher replans from wherever the noise
put the rover. :func:`warm_start` then fits the policy's mean action to the teacher's by
least squares (the log standard deviation, the exploration, is left alone) and the value
head to the teacher's discounted returns, so that PPO's first advantages come from a
critic that knows the policy rather than from random weights, which would drag the
cloned policy off. The teacher's steps update the ``VecNormalize`` statistics but are not
counted in the model's timesteps.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO

from marstta.core.validation import non_negative
from marstta.nav.agents import make_agent

from .checks import positive_int


@dataclass(frozen=True)
class Demonstrations:
    """A teacher's steps, in order: raw observations (dict of (n, ...) arrays), its
    noise-free actions (n, 2), the env's rewards (n,) and episode ends (n,: the episode
    ended after this step)."""

    obs: dict[str, np.ndarray]
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray

    def __len__(self) -> int:
        return len(self.actions)


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Discounted returns (T, n_envs) of rewards (T, n_envs); ``dones[t]`` ends an episode
    after step t. Episodes still running at T are cut there (no bootstrap)."""
    out = np.zeros_like(rewards, dtype=np.float64)
    running = np.zeros(rewards.shape[1])
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * running * (1.0 - dones[t])
        out[t] = running
    return out


def demonstrations(make_env: Callable[[], gym.Env], teacher: str, n_steps: int,
                   noise_std: float = 0.0, seed: int = 0,
                   teacher_options: dict[str, Any] | None = None) -> Demonstrations:
    """Roll the agent ``teacher`` (made with ``teacher_options``) for ``n_steps`` steps in
    ``make_env()`` (episodes in turn, the first reset with ``seed``), executing its
    actions plus Gaussian noise of ``noise_std`` (clipped to [-1, 1]; drawn from
    ``seed``). An episode the teacher gives up on (``no_path``) ends there."""
    n_steps = positive_int("n_steps", n_steps)
    non_negative("noise_std", noise_std)
    rng = np.random.default_rng(seed)
    env = make_env()
    observations, actions, rewards, dones = [], [], [], []
    try:
        obs, info = env.reset(seed=seed)
        options = dict(teacher_options or {})
        agent = make_agent(teacher, **options)
        agent.reset(env, obs, info)
        while len(actions) < n_steps:
            action = np.asarray(agent.act(obs, info), np.float32)
            noisy = np.clip(action + noise_std * rng.standard_normal(2), -1.0, 1.0)
            observations.append({k: np.array(v) for k, v in obs.items()})
            obs, reward, terminated, truncated, info = env.step(noisy.astype(np.float32))
            actions.append(action)
            rewards.append(float(reward))
            done = terminated or truncated or agent.gave_up
            dones.append(done)
            if done:
                obs, info = env.reset()
                agent = make_agent(teacher, **options)
                agent.reset(env, obs, info)
    finally:
        env.close()
    return Demonstrations({k: np.stack([o[k] for o in observations]) for k in observations[0]},
                          np.array(actions), np.array(rewards), np.array(dones, bool))


def _demonstrations(args: tuple) -> Demonstrations:
    return demonstrations(*args)


def collect_demonstrations(make_env: Callable[[], gym.Env], teacher: str, n_steps: int,
                           noise_std: float = 0.0, seed: int = 0, workers: int = 1
                           ) -> Demonstrations:
    """:func:`demonstrations` split over ``workers`` processes (``make_env`` picklable),
    worker ``i`` seeded ``seed + i``; their steps one after another."""
    workers = positive_int("workers", workers)
    share = -(-positive_int("n_steps", n_steps) // workers)
    jobs = [(make_env, teacher, share, noise_std, seed + i) for i in range(workers)]
    if workers == 1:
        parts = [_demonstrations(jobs[0])]
    else:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            parts = pool.map(_demonstrations, jobs)
    return Demonstrations({k: np.concatenate([p.obs[k] for p in parts]) for k in parts[0].obs},
                          *(np.concatenate([getattr(p, f) for p in parts])
                            for f in ("actions", "rewards", "dones")))


def clone(model: PPO, obs: dict[str, np.ndarray], actions: np.ndarray, returns: np.ndarray,
          epochs: int, batch_size: int = 256, learning_rate: float = 1e-3) -> float:
    """Fit ``model``'s mean action to ``actions`` and its value to ``returns`` on the
    normalised ``obs`` (least squares, Adam, ``epochs`` passes); returns the last epoch's
    mean squared error of the mean action."""
    epochs = positive_int("epochs", epochs)
    policy = model.policy
    params = [p for name, p in policy.named_parameters() if name != "log_std"]
    optim = torch.optim.Adam(params, lr=learning_rate)
    target = torch.as_tensor(actions, dtype=torch.float32)
    value_target = torch.as_tensor(returns, dtype=torch.float32)
    tensors = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in obs.items()}
    rng = np.random.default_rng(model.seed)
    policy.set_training_mode(True)
    for _ in range(epochs):
        losses = []
        for idx in np.array_split(rng.permutation(len(target)),
                                  max(1, math.ceil(len(target) / batch_size))):
            batch = {k: v[idx] for k, v in tensors.items()}
            mean = policy.get_distribution(batch).distribution.mean
            action_loss = torch.mean((mean - target[idx]) ** 2)
            value_loss = torch.mean((policy.predict_values(batch)[:, 0] - value_target[idx]) ** 2)
            optim.zero_grad()
            (action_loss + value_loss).backward()
            optim.step()
            losses.append(float(action_loss.detach()))
    policy.set_training_mode(False)
    return float(np.mean(losses))


def warm_start(model: PPO, demos: Demonstrations, epochs: int) -> float:
    """Feed ``demos``' observations to ``model``'s ``VecNormalize`` statistics, then
    :func:`clone` them (actions, and values: the discounted returns scaled as the
    normalised rewards are); returns the mean action's final squared error."""
    venv = model.get_vec_normalize_env()
    if venv is None:
        raise ValueError("warm_start needs a model trained under VecNormalize")
    for key in venv.norm_obs_keys:
        venv.obs_rms[key].update(demos.obs[key])
    returns = discounted_returns(demos.rewards[:, None], demos.dones[:, None].astype(float),
                                 model.gamma)[:, 0]
    if venv.norm_reward:
        venv.ret_rms.update(returns)
        returns = returns / np.sqrt(venv.ret_rms.var + venv.epsilon)
    return clone(model, venv.normalize_obs(demos.obs), demos.actions, returns, epochs,
                 model.batch_size)
