"""Inverse distance weighting of unknown cells (paper eq 1).

``Z = sum(Z_i / D_i^p) / sum(1 / D_i^p)`` over the ``k`` nearest known cells within
``radius_m`` of an unknown cell; cells with no known cell within the radius stay
unknown. Filled cells take the label of their nearest known cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter
from scipy.spatial import cKDTree

from marstta.core.validation import grid_array, integer_at_least, positive


@dataclass(frozen=True)
class IDWParams:
    """Inverse distance weighting: ``radius_m`` 0.2 (ten cells at 0.02 m, the gaps
    stereo leaves between samples near the rover), ``k`` 8 neighbours, ``power`` 2."""

    radius_m: float = 0.2
    k: int = 8
    power: float = 2.0

    def __post_init__(self) -> None:
        positive("radius_m", self.radius_m)
        positive("power", self.power)
        integer_at_least("k", self.k, 1)


def idw_fill(
    elevation: np.ndarray,
    resolution: float,
    params: IDWParams | None = None,
    labels: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Fill the unknown (NaN) cells of ``elevation`` (rows, cols) from known ones.

    Returns the filled float32 elevation and, when ``labels`` (rows, cols, class
    ids with ``UNKNOWN_LABEL`` for none) is given, the labels with filled cells set
    to the label of their nearest known cell. Known cells are returned unchanged.
    """
    params = IDWParams() if params is None else params
    z = grid_array("elevation", elevation)
    res = positive("resolution", resolution)
    if labels is not None and np.shape(labels) != z.shape:
        raise ValueError(f"labels must have the shape of elevation {z.shape}, "
                         f"got {np.shape(labels)}")
    out = z.astype(np.float32, copy=True)
    lab_out = None if labels is None else np.asarray(labels).copy()
    known = np.isfinite(z)
    if known.all() or not known.any():
        return out, lab_out
    radius_cells = params.radius_m / res
    # candidates: unknown cells with a known cell in the enclosing square (cheap box sum)
    side = 2 * int(np.floor(radius_cells)) + 1
    near = uniform_filter(known.astype(np.float32), size=side, mode="constant") > 0.5 / side**2
    targets = np.argwhere(near & ~known)
    if targets.size == 0:
        return out, lab_out
    sources = np.argwhere(known)
    tree = cKDTree(sources)
    k = min(params.k, len(sources))
    # scipy's bound is strict: widen it by a hair so that the radius itself is included
    dist, idx = tree.query(targets, k=k, distance_upper_bound=radius_cells * (1 + 1e-9))
    dist = dist.reshape(len(targets), k)
    idx = idx.reshape(len(targets), k)
    found = np.isfinite(dist)
    has_any = found[:, 0]
    src_z = z[sources[:, 0], sources[:, 1]].astype(np.float64)
    safe_idx = np.where(found, idx, 0)
    w = np.where(found, 1.0 / np.maximum(dist * res, 1e-12) ** params.power, 0.0)
    filled = (w * src_z[safe_idx]).sum(axis=1) / np.where(has_any, w.sum(axis=1), 1.0)
    t = targets[has_any]
    out[t[:, 0], t[:, 1]] = filled[has_any]
    if lab_out is not None:
        nearest = sources[idx[has_any, 0]]
        lab_out[t[:, 0], t[:, 1]] = lab_out[nearest[:, 0], nearest[:, 1]]
    return out, lab_out

