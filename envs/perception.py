"""What the rover knows of the ground: the privileged terrain, or its own Navcam map.

Both kinds expose the same surface, read by the environment (its egocentric map
patch) and by planning agents: ``elevation`` (rows, cols) float32 metres with NaN
unknown, ``labels`` uint8 class ids (255 unlabelled; None when the map has no labels at
all, classifier mode "none": then the cost is geometry only), ``features`` (the TTA terrain
features of ``elevation``), ``cost`` (the TTA-GEP cost at zero attitude),
``resolution`` and ``origin`` of the grid, and ``version``, which grows whenever the
map changes.

* :class:`GroundTruthMap`: the episode's terrain averaged to ``resolution_m``,
  analysed once.
* :class:`NavcamMap`: the map the rover builds from its Navcam stereo pairs
  (:class:`~marstta.envs.navcam_mapper.NavcamMapper`), re-analysed after each update.
"""

from __future__ import annotations

import mujoco
import numpy as np

from marstta.tta import TTAParams, gep_cost, terrain_features
from marstta.tta.classes import UNKNOWN_LABEL
from marstta.tta.classifier import TerrainClassifier
from marstta.tta.features import TerrainFeatures

from .navcam_mapper import NavcamMapper, NavcamMapperParams
from .terrain import Terrain

#: Perception modes of the environment and of planning agents.
PERCEPTIONS = ("ground_truth", "navcam")

#: Plane-fit window of the analysis, metres: 0.5 m, a wheel diameter.
WINDOW_M = 0.5


def analysis_params(resolution: float) -> TTAParams:
    """TTA parameters whose plane-fit window spans about :data:`WINDOW_M` at ``resolution``."""
    return TTAParams(window=max(3, 2 * int(round(WINDOW_M / 2 / resolution)) + 1))


class _AnalysedMap:
    """Shared part: the analysis of an elevation and label grid."""

    elevation: np.ndarray
    labels: np.ndarray | None
    features: TerrainFeatures
    cost: np.ndarray
    resolution: float
    origin: tuple[float, float]
    version: int = 0

    def _analyse(self, elevation: np.ndarray, labels: np.ndarray | None) -> None:
        self.elevation = np.asarray(elevation, dtype=np.float32)
        self.labels = None if labels is None else np.asarray(labels, dtype=np.uint8)
        params = analysis_params(self.resolution)
        self.features = terrain_features(self.elevation, self.resolution, params=params)
        self.cost = gep_cost(self.features, self.labels, params)
        self.version += 1

    def close(self) -> None:
        """Release what the map holds (renderers)."""


class GroundTruthMap(_AnalysedMap):
    """The privileged terrain at ``resolution_m`` (never coarser than the terrain's own)."""

    def __init__(self, terrain: Terrain, resolution_m: float) -> None:
        coarse = terrain if terrain.resolution >= resolution_m * (1 - 1e-9) \
            else terrain.resample(resolution_m)
        self.resolution = coarse.resolution
        self.origin = coarse.origin
        self._analyse(coarse.height, coarse.labels)

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to forget: the truth is known from the start."""

    def update(self) -> bool:
        """The truth does not change; returns False."""
        return False


class NavcamMap(_AnalysedMap):
    """The map built from the Navcam frames of the rover in ``model`` / ``data``.

    ``labeller`` (a :class:`~marstta.tta.classifier.TerrainClassifier`) labels each
    left image; None leaves the labels to ``params.oracle_labels``, and with neither
    the map has no labels (``labels`` None, geometry-only cost).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, terrain: Terrain,
                 params: NavcamMapperParams, labeller: TerrainClassifier | None = None) -> None:
        self.mapper = NavcamMapper(model, data, terrain, params)
        self.labeller = labeller
        self._labelled = labeller is not None or params.oracle_labels is not None
        self.resolution = params.resolution_m
        self.origin = self.mapper.grid.origin

    def reset(self, rng: np.random.Generator) -> None:
        """Forget the map and take the first frame at the current pose; ``rng`` draws
        the episode's RANSAC samples and pose error."""
        self.mapper.rng = rng
        self.mapper.reset()
        self.update()

    def update(self) -> bool:
        """Fuse a new stereo frame at the current state and re-analyse; returns True."""
        grid = self.mapper.update(self.labeller)
        labels = np.nan_to_num(grid["label"], nan=UNKNOWN_LABEL) if self._labelled else None
        self._analyse(grid["elevation"], labels)
        return True

    def close(self) -> None:
        self.mapper.close()
