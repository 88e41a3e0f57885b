"""The TTA-GEP traversability cost (paper eqs 11-12, Table 3).

For a cell with valid features::

    C_GEP = P_s * slope/slope_thr + P_r * R/R_thr + P_h * H/H_thr + P_tc * S_tc      (eq 12)

The normalisation coefficients of eq 12 are alpha = 1/slope_thr, beta = 1/R_thr,
gamma = 1/H_thr and delta = 1: each geometric term is its feature divided by its
Table 3 threshold, so on a passable cell every term is in [0, 1], and with the
weights summing to 1 so is the cost. A cell is impassable (cost exactly 1) when a
feature exceeds its threshold, when its class's semantic cost is 1 (rock, ridge,
sand, ... by default), or when the safe-attitude check of eq 11 fails:
``|c_pitch| + slope > s_pitch`` or ``|c_roll| + slope > s_roll``. Passable cells are
kept strictly below 1 (at most the largest float32 below 1). Cells without valid
features get ``params.unknown_cost``, or 1 if their class is impassable.

Without labels (``labels=None``) the analysis is geometry only (the paper's
Figure 6(a)): every cell is costed as soil, the cheapest class.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from marstta.core.classes import NUM_CLASSES, UNKNOWN_LABEL, TerrainClass
from marstta.core.grid import COST, LABEL, GridMap
from marstta.core.validation import finite

from .features import TerrainFeatures
from .params import TTAParams

#: Largest float32 below 1: the highest cost of a passable cell.
MAX_PASSABLE_COST = float(np.nextafter(np.float32(1.0), np.float32(0.0)))


def gep_cost(
    features: TerrainFeatures,
    labels: np.ndarray | None = None,
    params: TTAParams | None = None,
    attitude: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """TTA-GEP cost of every cell, float32 in [0, 1], 1 meaning impassable.

    Parameters
    ----------
    features : output of :func:`marstta.tta.terrain_features`.
    labels : (rows, cols) integer class ids (``UNKNOWN_LABEL`` = 255 for unlabelled
        cells), or None for the geometry-only analysis.
    params : thresholds, weights and class costs.
    attitude : current (pitch, roll) of the rover in degrees, for eq 11.
    """
    params = TTAParams() if params is None else params
    if not isinstance(features, TerrainFeatures):
        raise ValueError(f"features must be a TerrainFeatures, got {type(features).__name__}")
    if len(attitude) != 2:
        raise ValueError(f"attitude must be (pitch_deg, roll_deg), got {attitude!r}")
    pitch = abs(finite("attitude pitch_deg", attitude[0]))
    roll = abs(finite("attitude roll_deg", attitude[1]))
    table = np.full(256, np.nan, np.float32)  # semantic cost per label value, NaN = not a class
    if labels is None:  # every cell costed as soil; a zero-stride view, no array is made
        lab = np.broadcast_to(np.uint8(TerrainClass.SOIL), features.shape)
        table[TerrainClass.SOIL] = params.semantic_cost[TerrainClass.SOIL]
        per_cell = False
    else:
        lab = np.asarray(labels)
        if lab.shape != features.shape:
            raise ValueError(f"labels must have the shape of the features {features.shape}, "
                             f"got {lab.shape}")
        if lab.dtype.kind not in "iu":
            raise ValueError(f"labels must be an integer array, got dtype {lab.dtype}")
        if lab.dtype != np.uint8:
            if lab.size and (lab.min() < 0 or lab.max() > 255):
                raise ValueError("labels hold ids outside 0..255")
            lab = lab.astype(np.uint8)
        table[:NUM_CLASSES] = params.semantic_cost
        table[UNKNOWN_LABEL] = params.unlabeled_semantic_cost
        per_cell = True
    # eq 11 folded into one slope limit: slope > min(s_pitch - |c_pitch|, s_roll - |c_roll|)
    attitude_limit = min(params.safe_pitch_deg - pitch, params.safe_roll_deg - roll)
    cost, bad = _gep_cost_kernel(
        features.slope_deg, features.roughness_m, features.step_m, features.valid,
        np.ascontiguousarray(lab) if per_cell else lab, table,
        params.slope_threshold_deg, params.roughness_threshold_m, params.height_threshold_m,
        attitude_limit, params.weight_slope, params.weight_roughness, params.weight_step,
        params.weight_semantic, params.unknown_cost, MAX_PASSABLE_COST,
    )
    if bad >= 0:
        raise ValueError(f"labels hold unknown class id {bad}; valid ids are 0..{NUM_CLASSES - 1}"
                         f" and {UNKNOWN_LABEL} (unlabelled)")
    return cost


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _gep_cost_kernel(slope, rough, step, valid, labels, table, slope_thr, rough_thr, step_thr,
                     attitude_limit, w_slope, w_rough, w_step, w_sem, unknown_cost, max_passable):
    """Eq 12 per cell with the impassability rules; returns (cost, first bad label or -1)."""
    rows, cols = slope.shape
    out = np.empty((rows, cols), np.float32)
    a_s = w_slope / slope_thr
    a_r = w_rough / rough_thr
    a_h = w_step / step_thr
    for i in range(rows):
        for j in range(cols):
            sem = table[labels[i, j]]
            if sem != sem:
                return out, np.int64(labels[i, j])
            if not valid[i, j]:  # no geometry: the class alone may still forbid the cell
                out[i, j] = 1.0 if sem >= 1.0 else unknown_cost
                continue
            s = slope[i, j]
            r = rough[i, j]
            hh = step[i, j]
            blocked = (s > slope_thr) | (r > rough_thr) | (hh > step_thr) | (sem >= 1.0) \
                | (s > attitude_limit)
            c = a_s * s + a_r * r + a_h * hh + w_sem * sem
            out[i, j] = 1.0 if blocked else min(c, max_passable)
    return out, np.int64(-1)


def add_gep_cost(grid: GridMap, features: TerrainFeatures, params: TTAParams | None = None,
                 attitude: tuple[float, float] = (0.0, 0.0), semantic: bool = True
                 ) -> np.ndarray:
    """The GEP cost of ``grid`` as a filter: :func:`gep_cost` of ``features`` and, when
    ``semantic`` and the map has one, its ``label`` layer, written as the ``cost`` layer
    (float32 (rows, cols)); returns the layer."""
    labels = grid[LABEL] if semantic and LABEL in grid else None
    grid[COST] = gep_cost(features, labels, params, attitude=attitude)
    return grid[COST]
