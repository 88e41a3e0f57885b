"""Measurements of a planned path on a cost map: length and integrated terrain cost."""

from __future__ import annotations

import numpy as np

from marstta.core.grid import world_to_cell


def path_length(poses: np.ndarray) -> float:
    """Polyline length of the (N, >=2) poses, metres."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(poses[:, :2], axis=0).T).sum())


def resample(poses: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Midpoints (M, 2), lengths (M,) and segment index (M,) of pieces at most ``spacing``
    metres long covering the polyline through the (N, >=2) poses."""
    xy = np.asarray(poses, dtype=np.float64)[:, :2]
    seg = np.hypot(*np.diff(xy, axis=0).T)
    n = np.maximum(1, np.ceil(seg / spacing)).astype(np.int64)
    idx = np.repeat(np.arange(seg.size), n)
    first = np.repeat(np.cumsum(n) - n, n)
    frac = (np.arange(idx.size) - first + 0.5) / n[idx]
    mid = xy[idx] + frac[:, None] * (xy[idx + 1] - xy[idx])
    return mid, seg[idx] / n[idx], idx


def sample_cost(cost: np.ndarray, xy: np.ndarray, resolution: float,
                origin: tuple[float, float]) -> np.ndarray:
    """Cost (M,) of the cells under the world points xy (M, 2); 1 outside the map."""
    row, col = world_to_cell(xy, resolution, origin).T
    inside = (row >= 0) & (col >= 0) & (row < cost.shape[0]) & (col < cost.shape[1])
    out = np.ones(xy.shape[0], dtype=np.float64)
    out[inside] = cost[row[inside], col[inside]]
    return out


def path_cost(poses: np.ndarray, cost: np.ndarray, resolution: float,
              origin: tuple[float, float]) -> float:
    """Integrated terrain cost ``sum c ds`` (metres of cost-1 ground) along the poses."""
    if np.asarray(poses).shape[0] < 2:
        return 0.0
    mid, ds, _ = resample(poses, resolution / 2)
    return float((sample_cost(cost, mid, resolution, origin) * ds).sum())
