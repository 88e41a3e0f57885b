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
from .policy_io import PATCH_KEYS, load_policy

#: The shipped policy, under ``assets/``, and its warm start alone (the behaviour clone
#: PPO started from, to score how much of the skill is PPO's).
SHIPPED_POLICY = "ppo_marstta.pt"
SHIPPED_WARM_START = "ppo_marstta_bc.pt"
_VECTOR_KEYS = ("state", "goal")


class PolicyAgent:
    """Drives ``MarsTTA-v0`` with an exported policy (:mod:`marstta.rl.policy_io`).

    Observations are normalised with the policy's saved ``VecNormalize`` statistics before
    the forward pass; ``deterministic`` takes the mean action. ``stats()`` reports the
    inference time (s) as ``planning_time_s``; it never replans nor gives up.
    ``torch_threads``: torch's intra-op threads for this process (one forward pass is too
    small to share; extra threads only contend on a busy machine); None leaves them.
    ``perception``: the map the env must perceive (its ``local_map`` is cut from it).
    When a map patch the policy reads (``local_map``, and ``wide_map`` when it was trained
    with one) is not in the env's observation with the cells and cell size the policy was
    trained on, the agent cuts the policy's own from the map the env perceives, as the env
    would; map patches the policy does not read are ignored.
    """

    def __init__(self, path: str | Path, deterministic: bool = True,
                 torch_threads: int | None = 1, perception: str = "ground_truth") -> None:
        if torch_threads is not None:
            torch.set_num_threads(positive_int("torch_threads", torch_threads))
        self.policy, self.normalizer, self.metadata = load_policy(path)
        cells, cell_m, wide, wide_m = (self.metadata.pop(k) for k in PATCH_KEYS)
        self._patch_specs = {"local_map": (cells, cell_m)}
        if wide:
            self._patch_specs["wide_map"] = (wide, wide_m)
        self._patches: dict[str, MapPatch] = {}  # the patches the agent cuts itself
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
        env_specs = cfg.map_patches
        self._patches = {key: MapPatch.observation(key, *spec)
                         for key, spec in self._patch_specs.items()
                         if env_specs.get(key) != spec}
        self._env = env.unwrapped
        self._inference_s = 0.0

    def act(self, obs: dict, info: dict) -> np.ndarray:
        t0 = time.perf_counter()
        keys = (*_VECTOR_KEYS, *(k for k in self._patch_specs if k not in self._patches))
        missing = [k for k in keys if k not in obs]
        if missing:
            raise ValueError(f"observation lacks {missing}")
        obs = {k: np.asarray(obs[k], np.float32) for k in keys}
        if self._patches:
            base = self._env
            x, y, yaw = base.rover_pose()
            for key, patch in self._patches.items():
                obs[key] = patch.cut(base.perception.grid, x, y, yaw, base.ground_truth.grid)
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
