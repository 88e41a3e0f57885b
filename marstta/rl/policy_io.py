"""Export a trained policy to one ``.pt`` file and load it back with no pickled code.

The file is a plain dict saved with ``torch.save`` and read with
``torch.load(..., weights_only=True)``: tensors, strings and numbers only.

=================  =========================================================================
key                content
=================  =========================================================================
``format``         :data:`FORMAT`
``algo``           ``"ppo"`` or ``"sac"`` (which SB3 policy class the weights belong to)
``net_arch``       the policy's ``net_arch`` (dict of lists of layer widths)
``extractor``      :class:`~marstta.rl.policy.MarsTTAExtractor` keyword arguments
``map_patch_cells``  N of the (2, N, N) map patch
``map_patch_resolution_m``  its cell size (m)
``wide_map_cells``  M of the (2, M, M) ``wide_map`` patch, 0 when the policy reads none
``wide_map_resolution_m``  its cell size (m; 0.0 when none)
``obs_norm``       ``{"clip_obs", "epsilon", "keys": {key: {"mean", "var"}}}``: the
                   ``VecNormalize`` statistics, applied by :class:`ObsNormalizer`
``state_dict``     the policy's ``state_dict``
``metadata``       how it was trained (command, seed, steps, wall time), strings and numbers
=================  =========================================================================
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy, MultiInputActorCriticPolicy
from stable_baselines3.common.vec_env import VecNormalize
from stable_baselines3.sac.policies import MultiInputPolicy as SACMultiInputPolicy

from marstta.core.validation import positive

from .policy import GOAL_SIZE, MAP_CHANNELS, STATE_SIZE, MarsTTAExtractor

FORMAT = "marstta-policy/4"  # 3: the map patch's cell size is stored; 4: the wide map's
#: Older formats still read, and what their files lack: the patch cell size format 2
#: policies were trained on (m), no wide map.
_NO_WIDE = {"wide_map_cells": 0, "wide_map_resolution_m": 0.0}
LEGACY_FORMATS = {"marstta-policy/2": {"map_patch_resolution_m": 0.15, **_NO_WIDE},
                  "marstta-policy/3": _NO_WIDE}
_POLICY_CLASSES: dict[str, type[BasePolicy]] = {
    "ppo": MultiInputActorCriticPolicy,
    "sac": SACMultiInputPolicy,
}
#: The map patches' entries of a file, and what load_policy returns of them.
PATCH_KEYS = ("map_patch_cells", "map_patch_resolution_m", "wide_map_cells",
              "wide_map_resolution_m")
_KEYS = ("format", "algo", "net_arch", "extractor", *PATCH_KEYS, "obs_norm", "state_dict",
         "metadata")


def observation_space(map_patch_cells: int, wide_map_cells: int = 0) -> spaces.Dict:
    """The ``MarsTTA-v0`` observation space the policies read (no Navcam images), with a
    ``wide_map`` of ``wide_map_cells`` when that is > 0."""
    maps = {"local_map": int(map_patch_cells), "wide_map": int(wide_map_cells)}
    return spaces.Dict({
        "state": spaces.Box(-np.inf, np.inf, (STATE_SIZE,), np.float32),
        "goal": spaces.Box(-np.inf, np.inf, (GOAL_SIZE,), np.float32),
        **{key: spaces.Box(-np.inf, np.inf, (MAP_CHANNELS, n, n), np.float32)
           for key, n in maps.items() if n},
    })


ACTION_SPACE = spaces.Box(-1.0, 1.0, (2,), np.float32)


class ObsNormalizer:
    """``VecNormalize``'s observation transform with frozen statistics:
    ``clip((x - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` on the keys it has,
    the other keys unchanged."""

    def __init__(self, stats: dict[str, tuple[np.ndarray, np.ndarray]], clip_obs: float,
                 epsilon: float) -> None:
        self.stats = {k: (np.asarray(m, np.float64), np.asarray(v, np.float64))
                      for k, (m, v) in stats.items()}
        for k, (m, v) in self.stats.items():
            if m.shape != v.shape or not (np.isfinite(m).all() and np.isfinite(v).all()) \
                    or (v < 0).any():
                raise ValueError(f"normalisation statistics of {k!r} must be finite, "
                                 f"same-shape mean and non-negative var")
        self.clip_obs = positive("clip_obs", clip_obs)
        self.epsilon = positive("epsilon", epsilon)

    def __call__(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = dict(obs)
        for k, (mean, var) in self.stats.items():
            if k not in obs:
                raise ValueError(f"observation has no {k!r} key (has {sorted(obs)})")
            x = np.asarray(obs[k], np.float64)
            if x.shape[-mean.ndim:] != mean.shape:
                raise ValueError(f"observation {k!r} has shape {x.shape}, expected "
                                 f"(..., {', '.join(map(str, mean.shape))})")
            out[k] = np.clip((x - mean) / np.sqrt(var + self.epsilon),
                             -self.clip_obs, self.clip_obs).astype(np.float32)
        return out


def _algo_name(model: BaseAlgorithm) -> str:
    name = type(model).__name__.lower()
    if name not in _POLICY_CLASSES:
        raise ValueError(f"can export {sorted(_POLICY_CLASSES)} models, got {type(model).__name__}")
    return name


def export_policy(model: BaseAlgorithm, vec_normalize: VecNormalize | None, path: str | Path,
                  map_patch_resolution_m: float, metadata: dict[str, Any] | None = None,
                  wide_map_resolution_m: float | None = None) -> Path:
    """Write ``model``'s policy and ``vec_normalize``'s observation statistics to ``path``;
    ``map_patch_resolution_m`` (``wide_map_resolution_m``) the cell size (m) of the map
    patch (of the wide map, needed when the policy reads one) it was trained on."""
    algo = _algo_name(model)
    policy = model.policy
    extractor = policy.features_extractor if algo == "ppo" else policy.actor.features_extractor
    if not isinstance(extractor, MarsTTAExtractor):
        raise ValueError("the policy's features extractor must be MarsTTAExtractor")
    space = policy.observation_space
    wide = int(space["wide_map"].shape[1]) if "wide_map" in space.spaces else 0
    if wide and wide_map_resolution_m is None:
        raise ValueError("the policy reads a wide_map: give its wide_map_resolution_m")
    norm: dict[str, Any] = {"clip_obs": 10.0, "epsilon": 1e-8, "keys": {}}
    if vec_normalize is not None and vec_normalize.norm_obs:
        norm["clip_obs"] = float(vec_normalize.clip_obs)
        norm["epsilon"] = float(vec_normalize.epsilon)
        for key in vec_normalize.norm_obs_keys:
            rms = vec_normalize.obs_rms[key]
            norm["keys"][key] = {"mean": torch.as_tensor(rms.mean, dtype=torch.float64),
                                 "var": torch.as_tensor(rms.var, dtype=torch.float64)}
    blob = {
        "format": FORMAT,
        "algo": algo,
        "net_arch": policy.net_arch,
        "extractor": {"map_features": extractor.map_head[0].out_features,
                      "vector_features": extractor.mlp[-2].out_features,
                      "elevation_clip_m": extractor.elevation_clip_m,
                      "distance_scale_m": extractor.distance_scale_m},
        "map_patch_cells": int(space["local_map"].shape[1]),
        "map_patch_resolution_m": float(positive("map_patch_resolution_m",
                                                 map_patch_resolution_m)),
        "wide_map_cells": wide,
        "wide_map_resolution_m": (float(positive("wide_map_resolution_m",
                                                 wide_map_resolution_m)) if wide else 0.0),
        "obs_norm": norm,
        "state_dict": {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()},
        "metadata": dict(metadata or {}),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)  # never a half-written policy
    return path


def load_policy(path: str | Path) -> tuple[BasePolicy, ObsNormalizer, dict[str, Any]]:
    """The policy, its observation normaliser and its metadata from an exported ``path``;
    the metadata also holds the map patches it reads (:data:`PATCH_KEYS`).

    Raises ValueError naming the file when it is not a readable policy of this format.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no policy file at {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, OSError) as err:
        raise ValueError(f"{path} is not a readable policy file: {err}") from err
    if not isinstance(blob, dict) or (blob.get("format") != FORMAT
                                      and blob.get("format") not in LEGACY_FORMATS):
        raise ValueError(f"{path} is not a {FORMAT} file")
    if blob["format"] in LEGACY_FORMATS:
        blob = {**LEGACY_FORMATS[blob["format"]], **blob}
    missing = [k for k in _KEYS if k not in blob]
    if missing:
        raise ValueError(f"{path} lacks {missing}")
    algo = blob["algo"]
    if algo not in _POLICY_CLASSES:
        raise ValueError(f"{path}: unknown algo {algo!r}")
    norm = blob["obs_norm"]
    try:
        normalizer = ObsNormalizer(
            {k: (s["mean"].numpy(), s["var"].numpy()) for k, s in norm["keys"].items()},
            clip_obs=norm["clip_obs"], epsilon=norm["epsilon"])
        policy = _POLICY_CLASSES[algo](
            observation_space(blob["map_patch_cells"], blob["wide_map_cells"]), ACTION_SPACE,
            lambda _: 0.0,
            net_arch=blob["net_arch"], features_extractor_class=MarsTTAExtractor,
            features_extractor_kwargs=dict(blob["extractor"]))
        policy.load_state_dict(blob["state_dict"])
    except (KeyError, TypeError, AttributeError, RuntimeError, ValueError) as err:
        raise ValueError(f"{path}: corrupt policy file ({type(err).__name__}: {err})") from err
    policy.set_training_mode(False)
    patch = {k: (int if k.endswith("_cells") else float)(blob[k]) for k in PATCH_KEYS}
    return policy, normalizer, {**blob["metadata"], **patch}
