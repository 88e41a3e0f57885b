"""Warm start of a PPO policy by behaviour cloning a goal-seeking controller.

A PPO policy that starts from random weights drives with a mean speed of zero: it dithers
in place (no goal reached in the first 20 000 steps of the runs in ``docs/rl.md``).
:func:`warm_start` rolls :func:`goal_seeking_action` (the ``straight`` benchmark agent's
control law: full speed, steering ``gain * bearing / theta_ma`` clipped to [-1, 1]) in the
training envs, with Gaussian noise on the actions it executes (not on the ones it is cloned
on: DART, Laskey et al. 2017) so that the data also covers the states off its own track
that the clone will drift into, then fits the policy's mean action to it by least squares
(the log standard deviation, the exploration, is left alone) and the value head to the
teacher's discounted returns, so that PPO's first advantages come from a critic that knows
the policy rather than from random weights, which would drag the cloned policy off. PPO then
improves on it with the map patch, which the controller ignores. The teacher's steps update the
``VecNormalize`` statistics but are not counted in the model's timesteps.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from marstta.core.rover import RoverSpec
from marstta.core.validation import non_negative
from marstta.nav.agents import steer_toward

from .checks import positive_int


def goal_seeking_action(goal: np.ndarray, rover: RoverSpec | None = None,
                        gain: float = 2.0) -> np.ndarray:
    """Actions (B, 2) for goal observations (B, 3: forward, left, distance; m): speed 1,
    steering toward the goal's bearing within ``rover``'s steering limit (default: the
    default rover)."""
    g = np.asarray(goal, np.float64).reshape(-1, 3)
    bearing = np.arctan2(g[:, 1], g[:, 0])
    steer = steer_toward(bearing, RoverSpec() if rover is None else rover, gain)
    return np.stack([np.ones_like(steer), steer], axis=1).astype(np.float32)


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Discounted returns (T, n_envs) of rewards (T, n_envs); ``dones[t]`` ends an episode
    after step t. Episodes still running at T are cut there (no bootstrap)."""
    out = np.zeros_like(rewards, dtype=np.float64)
    running = np.zeros(rewards.shape[1])
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * running * (1.0 - dones[t])
        out[t] = running
    return out


def teacher_rollouts(venv: VecNormalize, n_steps: int, gamma: float, noise_std: float = 0.0,
                     rng: np.random.Generator | None = None
                     ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Drive ``venv`` with :func:`goal_seeking_action` plus Gaussian noise of ``noise_std``
    (clipped to [-1, 1]; ``rng`` draws it) for ``n_steps`` steps of each env.

    Returns the raw (unnormalised) observations, a dict of (n_steps * n_envs, ...) arrays,
    the teacher's noise-free actions (n_steps * n_envs, 2) and the discounted returns of ``venv``'s
    (normalised) rewards (n_steps * n_envs,), all in time-major order.
    """
    n_steps = positive_int("n_steps", n_steps)
    non_negative("noise_std", noise_std)
    rng = np.random.default_rng(0) if rng is None else rng
    venv.reset()
    rover = venv.get_attr("rover")[0]
    observations, actions, rewards, dones = [], [], [], []
    for _ in range(n_steps):
        raw = venv.get_original_obs()
        action = goal_seeking_action(raw["goal"], rover)
        noisy = np.clip(action + noise_std * rng.standard_normal(action.shape), -1.0, 1.0)
        _, reward, done, _ = venv.step(noisy.astype(np.float32))
        observations.append(raw)
        actions.append(action)
        rewards.append(reward)
        dones.append(done)
    obs = {k: np.concatenate([o[k] for o in observations]) for k in observations[0]}
    returns = discounted_returns(np.array(rewards), np.array(dones, np.float64), gamma)
    return obs, np.concatenate(actions), returns.reshape(-1)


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


def warm_start(model: PPO, n_steps: int, epochs: int, noise_std: float = 0.0) -> float:
    """Roll the teacher for ``n_steps`` steps per env in ``model``'s (VecNormalize) env, then
    :func:`clone` it (actions and values); ``noise_std``: the teacher's action noise;
    returns the mean action's final squared error."""
    venv = model.get_vec_normalize_env()
    if venv is None:
        raise ValueError("warm_start needs a model trained under VecNormalize")
    raw, actions, returns = teacher_rollouts(venv, n_steps, model.gamma, noise_std,
                                             np.random.default_rng(model.seed))
    return clone(model, venv.normalize_obs(raw), actions, returns, epochs, model.batch_size)
