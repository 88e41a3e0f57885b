"""Training-only reward shaping of ``MarsTTA-v0``: a potential over the goal's distance and
bearing.

:class:`GoalShapingWrapper` adds ``F = phi(s') - phi(s)`` to the env's reward at every step,

    phi(s) = -(distance_weight * d + bearing_weight_m * |b|)

with ``d`` the goal distance (m) and ``b = atan2(left, forward)`` the goal's bearing from the
rover's heading (rad, in [-pi, pi]), both read from ``obs["goal"]``. Over an episode the
added terms sum to ``phi(s_T) - phi(s_0)`` whatever the path (a detour that comes back costs
nothing), so the shaping only makes the signal denser: the env's progress term rewards
closing the distance, the bearing term rewards pointing at the goal, which a rover with a 5 m
minimum turning radius must do early to close to the 0.5 m tolerance instead of circling it.
Like the env's own progress term it is undiscounted (not exactly policy-invariant for
gamma < 1; Ng et al. 1999). Benchmarks score the env's outcome, never this reward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from marstta.core.validation import non_negative


@dataclass(frozen=True)
class ShapingParams:
    """Weights of the potential: reward per metre of distance, metres-equivalent per radian
    of bearing (0 and 0: no shaping)."""

    distance_weight: float = 0.0
    bearing_weight_m: float = 2.0

    def __post_init__(self) -> None:
        non_negative("distance_weight", self.distance_weight)
        non_negative("bearing_weight_m", self.bearing_weight_m)


def goal_potential(goal: np.ndarray, params: ShapingParams) -> float:
    """``phi`` of one ``obs["goal"]`` (forward, left, distance; m)."""
    forward, left, distance = (float(v) for v in np.asarray(goal).reshape(3))
    bearing = math.atan2(left, forward)
    return -(params.distance_weight * distance + params.bearing_weight_m * abs(bearing))


class GoalShapingWrapper(gym.Wrapper):
    """Adds ``phi(s') - phi(s)`` (:func:`goal_potential`) to the reward; the added term is
    also ``info["shaping_reward"]``."""

    def __init__(self, env: gym.Env, params: ShapingParams = ShapingParams()) -> None:
        super().__init__(env)
        if not isinstance(params, ShapingParams):
            raise ValueError(f"params must be a ShapingParams, got {type(params).__name__}")
        self.params = params
        self._phi = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._phi = goal_potential(obs["goal"], self.params)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        phi = goal_potential(obs["goal"], self.params)
        shaping, self._phi = phi - self._phi, phi
        info = {**info, "shaping_reward": shaping}
        return obs, float(reward) + shaping, terminated, truncated, info
