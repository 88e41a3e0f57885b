"""The features extractor of the MarsTTA policies: a small CNN on each map patch, an MLP
on the rover state and goal.

Inputs (one ``MarsTTA-v0`` observation, batched by stable-baselines3):

=============  ============  ===========================================================
key            shape         used as
=============  ============  ===========================================================
``local_map``  (B, 2, N, N)  channel 0 elevation (m, clipped to +-``elevation_clip_m``),
                             channel 1 TTA-GEP cost in [0, 1]; N = 32 by default
``wide_map``   (B, 2, M, M)  optional (the env's ``wide_map_cells`` M > 0): the coarse
                             patch, read like ``local_map`` by a CNN of its own
``state``      (B, 13)       only :data:`STATE_FEATURES` (roll, pitch, body-frame
                             velocities): absolute position and heading do not generalise
                             across terrains
``goal``       (B, 3)        goal forward, left, distance (m) in the heading frame, raw;
                             read as :func:`goal_features`: the bearing's cosine and sine
                             and the distance over ``distance_scale_m``
=============  ============  ===========================================================

Only ``state`` arrives normalised by ``VecNormalize``. The map patch is already in metres
and [0, 1]; the goal is read as its bearing (cos, sin) because a mean and variance
normalisation of (forward, left) leaves the bearing a hard function to learn, and the
bearing is what the steering has to follow (an earlier policy under-steered near the goal
and circled it).

CNN of each patch (N = 32): conv 5x5/2 -> 16 x 16 x 16, conv 3x3/2 -> 32 x 8 x 8,
conv 3x3/2 -> 32 x 4 x 4, flatten, linear -> ``map_features``. MLP:
``len(STATE_FEATURES) + 3`` -> ``vector_features`` -> ``vector_features``. Output: the
concatenation, ``P * map_features + vector_features`` wide (:attr:`features_dim`), P = 1,
or 2 with ``wide_map``, in the order ``local_map``, ``wide_map``, vector.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from .checks import positive_int

#: Indices of ``obs["state"]`` the policy reads: roll, pitch, body linear and angular velocity.
STATE_FEATURES = (3, 4, 7, 8, 9, 10, 11, 12)
STATE_SIZE = 13
GOAL_SIZE = 3
MAP_CHANNELS = 2
#: The map patches a policy may read, in the order of its features (the first is required).
MAP_KEYS = ("local_map", "wide_map")


def _check_space(observation_space: gym.Space) -> dict[str, int]:
    """Cells per side of each map patch the space holds (:data:`MAP_KEYS`); ValueError
    naming what does not fit."""
    if not isinstance(observation_space, gym.spaces.Dict):
        raise ValueError(f"observation_space must be a Dict, "
                         f"got {type(observation_space).__name__}")
    spaces = observation_space.spaces
    for key in ("state", "goal", "local_map"):
        if key not in spaces:
            raise ValueError(f"observation_space has no {key!r} key (has {sorted(spaces)})")
    if spaces["state"].shape != (STATE_SIZE,):
        raise ValueError(f"state must have shape ({STATE_SIZE},), got {spaces['state'].shape}")
    if spaces["goal"].shape != (GOAL_SIZE,):
        raise ValueError(f"goal must have shape ({GOAL_SIZE},), got {spaces['goal'].shape}")
    cells = {}
    for key in MAP_KEYS:
        if key not in spaces:
            continue
        shape = spaces[key].shape
        if len(shape) != 3 or shape[0] != MAP_CHANNELS or shape[1] != shape[2] or shape[1] < 8:
            raise ValueError(f"{key} must have shape ({MAP_CHANNELS}, N, N) with N >= 8, "
                             f"got {shape}")
        cells[key] = int(shape[1])
    return cells


def _patch_cnn(cells: int, features: int) -> tuple[nn.Sequential, nn.Sequential]:
    """The conv stack of an (B, 2, cells, cells) patch and its linear head to ``features``."""
    cnn = nn.Sequential(
        nn.Conv2d(MAP_CHANNELS, 16, 5, stride=2, padding=2), nn.ReLU(),
        nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
        nn.Conv2d(32, 32, 3, stride=2, padding=1), nn.ReLU(),
        nn.Flatten(),
    )
    with torch.no_grad():
        flat = cnn(torch.zeros(1, MAP_CHANNELS, cells, cells)).shape[1]
    return cnn, nn.Sequential(nn.Linear(flat, features), nn.ReLU())


def goal_features(goal: torch.Tensor, distance_scale_m: float) -> torch.Tensor:
    """(B, 3) goal (forward, left, distance; m) -> (B, 3): cos and sin of the goal's bearing
    from the heading, distance / ``distance_scale_m``."""
    distance = torch.linalg.vector_norm(goal[:, :2], dim=1, keepdim=True)
    unit = goal[:, :2] / distance.clamp_min(1e-6)
    return torch.cat([unit, distance / distance_scale_m], dim=1)


class MarsTTAExtractor(BaseFeaturesExtractor):
    """Features of a ``MarsTTA-v0`` observation (see the module docstring for the shapes).

    ``map_features``, ``vector_features``: widths of the two branches;
    ``elevation_clip_m``: elevations beyond +- this (m) are clipped before the CNN;
    ``distance_scale_m``: the goal distance is divided by this (m). A ``wide_map`` in the
    space gets a CNN of its own (``wide_cnn``, ``wide_head``).
    """

    def __init__(self, observation_space: gym.spaces.Dict, map_features: int = 128,
                 vector_features: int = 64, elevation_clip_m: float = 1.0,
                 distance_scale_m: float = 10.0) -> None:
        cells = _check_space(observation_space)
        map_features = positive_int("map_features", map_features)
        vector_features = positive_int("vector_features", vector_features)
        if not elevation_clip_m > 0:
            raise ValueError(f"elevation_clip_m must be positive, got {elevation_clip_m!r}")
        if not distance_scale_m > 0:
            raise ValueError(f"distance_scale_m must be positive, got {distance_scale_m!r}")
        super().__init__(observation_space,
                         features_dim=int(len(cells) * map_features + vector_features))
        self.elevation_clip_m = float(elevation_clip_m)
        self.distance_scale_m = float(distance_scale_m)
        # the names of the local_map branch are those of the policies saved before wide_map
        self.cnn, self.map_head = _patch_cnn(cells["local_map"], map_features)
        self.wide = "wide_map" in cells
        if self.wide:
            self.wide_cnn, self.wide_head = _patch_cnn(cells["wide_map"], map_features)
        self.register_buffer("state_index", torch.tensor(STATE_FEATURES, dtype=torch.long),
                             persistent=False)
        self.mlp = nn.Sequential(
            nn.Linear(len(STATE_FEATURES) + GOAL_SIZE, int(vector_features)), nn.ReLU(),
            nn.Linear(int(vector_features), int(vector_features)), nn.ReLU(),
        )

    def _clipped(self, patch: torch.Tensor) -> torch.Tensor:
        """(B, 2, N, N) patch with its elevation channel clipped."""
        clip = self.elevation_clip_m
        return torch.cat([patch[:, :1].clamp(-clip, clip), patch[:, 1:]], dim=1)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = [self.map_head(self.cnn(self._clipped(observations["local_map"])))]
        if self.wide:
            parts.append(self.wide_head(self.wide_cnn(self._clipped(observations["wide_map"]))))
        vector = torch.cat([observations["state"].index_select(1, self.state_index),
                            goal_features(observations["goal"], self.distance_scale_m)], dim=1)
        return torch.cat([*parts, self.mlp(vector)], dim=1)
