"""The shipped RL policy as a benchmark agent (``marstta bench --agents ppo``)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from marstta.assets import asset_path
from marstta.envs.map_lookup import MapPatch
from marstta.envs.perception import PERCEPTIONS

from .checks import positive_int
from .policy_io import load_policy

#: The shipped policy, under ``assets/``, and its warm start alone (the behaviour clone
#: PPO started from, to score how much of the skill is PPO's).
SHIPPED_POLICY = "ppo_marstta.pt"
SHIPPED_WARM_START = "ppo_marstta_bc.pt"
_POLICY_KEYS = ("state", "goal", "local_map")


class PolicyAgent:
    """Drives ``MarsTTA-v0`` with an exported policy (:mod:`marstta.rl.policy_io`).

    Observations are normalised with the policy's saved ``VecNormalize`` statistics before
    the forward pass; ``deterministic`` takes the mean action. ``stats()`` reports the
    inference time (s) as ``planning_time_s``; it never replans nor gives up.
    ``torch_threads``: torch's intra-op threads for this process (one forward pass is too
    small to share; extra threads only contend on a busy machine); None leaves them.
    ``perception``: the map the env must perceive (its ``local_map`` is cut from it).
    When the env's map patch (``map_patch_cells``, ``map_patch_resolution_m``) is not the
    one the policy was trained on, the agent cuts the policy's own patch from the map the
    env perceives, as the env would.
    """

    def __init__(self, path: str | Path, deterministic: bool = True,
                 torch_threads: int | None = 1, perception: str = "ground_truth") -> None:
        if torch_threads is not None:
            torch.set_num_threads(positive_int("torch_threads", torch_threads))
        self.policy, self.normalizer, self.metadata = load_policy(path)
        self._patch_spec = (self.metadata.pop("map_patch_cells"),
                            self.metadata.pop("map_patch_resolution_m"))
        self._patch: MapPatch | None = None
        self._env: Any = None
        self.deterministic = bool(deterministic)
        self.perception = perception
        self.gave_up = False
        self._inference_s = 0.0

    def reset(self, env: Any, obs: dict, info: dict) -> None:
        cfg = env.unwrapped.config
        if cfg.perception != self.perception:
            raise ValueError(f"a {self.perception!r} policy agent needs the env's perception "
                             f"to be {self.perception!r}, got {cfg.perception!r}")
        same = (cfg.map_patch_cells, cfg.map_patch_resolution_m) == self._patch_spec
        self._patch = None if same else MapPatch(*self._patch_spec)
        self._env = env.unwrapped
        self._inference_s = 0.0

    def act(self, obs: dict, info: dict) -> np.ndarray:
        t0 = time.perf_counter()
        missing = [k for k in _POLICY_KEYS if k not in obs]
        if missing:
            raise ValueError(f"observation lacks {missing}")
        obs = {k: np.asarray(obs[k], np.float32) for k in _POLICY_KEYS}
        if self._patch is not None:
            base = self._env
            x, y, yaw = base.rover_pose()
            obs["local_map"] = self._patch.cut(base.perception.grid, x, y, yaw,
                                               base.ground_truth.grid)
        x = self.normalizer(obs)
        if not all(np.isfinite(v).all() for v in x.values()):
            raise ValueError("observation has non-finite values")
        with torch.no_grad():
            action, _ = self.policy.predict(x, deterministic=self.deterministic)
        self._inference_s += time.perf_counter() - t0
        return np.clip(np.asarray(action, np.float32).reshape(2), -1.0, 1.0)

    def stats(self) -> dict[str, float]:
        return {"planning_time_s": self._inference_s, "replans": 0}


def make_ppo_agent(perception: str = "ground_truth", path: str | Path | None = None,
                   deterministic: bool = True, torch_threads: int | None = 1,
                   **options: Any) -> PolicyAgent:
    """The ``ppo`` agent: the shipped policy (``path=None``) or an exported one at ``path``.

    The policy reads the env's ``local_map`` patch, which is cut from the map the env
    perceives: the ground truth, or the Navcam map with ``perception="navcam"`` (the
    shipped policy was trained on ground-truth patches only).
    """
    if perception not in PERCEPTIONS:
        raise ValueError(f"perception must be one of {PERCEPTIONS}, got {perception!r}")
    if options:
        raise ValueError(f"unknown ppo agent options {sorted(options)}; "
                         f"valid are path, deterministic, torch_threads")
    return PolicyAgent(asset_path(SHIPPED_POLICY) if path is None else path, deterministic,
                       torch_threads, perception)


def make_bc_agent(perception: str = "ground_truth", **options: Any) -> PolicyAgent:
    """The ``ppo_bc`` agent: the shipped policy's warm start alone (before PPO); options
    as :func:`make_ppo_agent`'s (``path`` excepted)."""
    if "path" in options:
        raise ValueError("the ppo_bc agent is the shipped warm start; use ppo with path=")
    return make_ppo_agent(perception, asset_path(SHIPPED_WARM_START), **options)
