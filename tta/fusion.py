"""A global 2.5D map fused incrementally from successive point clouds (sections 3.1-3.2).

Each frame's cloud (world metres) goes through the TTA core's voxel downsampling and
RANSAC ground filter (:mod:`marstta.tta.pointcloud`; downsampling first, so RANSAC
judges one point per voxel); its points are stored per
cell, newest first, at most ``max_points_per_cell`` per cell (older ones are
dropped). Only the cells the frame covers are then recomputed, by the section 3.2
rule over every point the cell holds (one point: its height and label; two: the
higher; more: the median, i.e. the point of rank ``n // 2`` by height, the rule of
:func:`marstta.tta.project_to_grid`), with the spread (standard deviation, m) of
those heights. Unknown cells within the IDW radius of the covered cells are then
refilled by inverse distance weighting (eq 1, :func:`marstta.tta.idw_fill`) from the
measured cells, so the ``elevation`` layer always equals ``idw_fill`` of the measured
heights.

Layers of :attr:`MapFusion.grid`: ``elevation`` (m, measured or filled, NaN unknown),
``label`` (class id as float, ``UNKNOWN_LABEL`` where none), ``count`` (points a cell
received so far, 0 where filled or unknown), ``spread_m`` (NaN where not measured).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from marstta.core.classes import UNKNOWN_LABEL
from marstta.core.grid import COUNT, ELEVATION, LABEL, GridMap

from .idw import IDWParams, idw_fill
from .pointcloud import (
    CloudFilterParams,
    check_cloud,
    project_median_rank,
    ransac_ground_filter,
    voxel_downsample,
)

#: Layer of the per-cell standard deviation of the stored heights (m).
SPREAD = "spread_m"
#: Smallest point store allocated (points).
_MIN_CAPACITY = 1 << 16


@dataclass(frozen=True)
class FusionParams:
    """Map fusion settings.

    ``max_points_per_cell`` 64: the newest points a cell keeps for its median (about
    16 frames of a cell seen up close). ``ransac_filter`` runs the RANSAC ground
    filter on each frame. ``cloud`` holds the filter and voxel sizes; ``idw`` the
    fill (None: no fill).
    """

    max_points_per_cell: int = 64
    ransac_filter: bool = True
    cloud: CloudFilterParams = field(default_factory=CloudFilterParams)
    idw: IDWParams | None = field(default_factory=IDWParams)

    def __post_init__(self) -> None:
        v = self.max_points_per_cell
        if isinstance(v, bool) or int(v) != v or v < 1:
            raise ValueError(f"max_points_per_cell must be an integer >= 1, got {v!r}")
        if not isinstance(self.cloud, CloudFilterParams):
            raise ValueError("cloud must be a CloudFilterParams")
        if self.idw is not None and not isinstance(self.idw, IDWParams):
            raise ValueError("idw must be an IDWParams or None")


@dataclass(frozen=True)
class FusionUpdate:
    """What one frame changed: ``points`` kept after filtering and inside the map,
    ``cells`` (K,) flat indices of the recomputed cells, and ``window`` (r0, r1, c0,
    c1) the half-open row and column range whose ``elevation``/``label`` may have
    changed (empty when nothing did)."""

    points: int
    cells: np.ndarray
    window: tuple[int, int, int, int]


class MapFusion:
    """A global grid map built from successive world-frame clouds.

    Parameters
    ----------
    shape : (rows, cols) of the map.
    resolution : cell side, m.
    origin : world (x, y) of the lower-left corner of cell (0, 0), m.
    params : fusion settings.
    """

    def __init__(self, shape: tuple[int, int], resolution: float,
                 origin: tuple[float, float] = (0.0, 0.0),
                 params: FusionParams | None = None) -> None:
        self.params = FusionParams() if params is None else params
        self.grid = GridMap(shape, resolution, origin)
        for name, fill in ((ELEVATION, np.nan), (LABEL, UNKNOWN_LABEL), (COUNT, 0.0),
                           (SPREAD, np.nan)):
            self.grid.add_layer(name, fill)
        n_cells = self.grid.shape[0] * self.grid.shape[1]
        self._measured = np.full(self.grid.shape, np.nan, np.float32)
        self._measured_label = np.full(self.grid.shape, UNKNOWN_LABEL, np.uint8)
        self._head = np.full(n_cells, -1, np.int64)
        self._stored = np.zeros(n_cells, np.int32)
        self._z = np.empty(0, np.float64)
        self._lab = np.empty(0, np.uint8)
        self._next = np.empty(0, np.int64)
        self._used = 0
        self._live = 0

    @property
    def measured_elevation(self) -> np.ndarray:
        """(rows, cols) float32 heights from points only (NaN where none), read-only view."""
        view = self._measured.view()
        view.flags.writeable = False
        return view

    @property
    def stored_points(self) -> int:
        """Points currently held for the medians (at most ``max_points_per_cell`` a cell)."""
        return self._live

    def integrate(self, points: np.ndarray, rng: np.random.Generator,
                  labels: np.ndarray | None = None) -> FusionUpdate:
        """Fuse one cloud: ``points`` (N, 3) world metres, ``labels`` (N,) class ids or None.

        ``rng`` draws the RANSAC samples. An empty cloud, or one entirely outside the
        map, changes nothing.
        """
        pts, lab = check_cloud(points, labels)
        p = self.params
        nothing = FusionUpdate(points=0, cells=np.zeros(0, np.int64), window=(0, 0, 0, 0))
        if len(pts) == 0:
            return nothing
        if lab is None:
            lab = np.full(len(pts), UNKNOWN_LABEL, np.uint8)
        pts, lab = voxel_downsample(pts, p.cloud.voxel_size_m, lab)  # first: RANSAC on fewer
        if p.ransac_filter:
            keep = ransac_ground_filter(pts, rng, p.cloud)
            pts, lab = pts[keep], lab[keep]
        inside = self.grid.contains(pts[:, :2])
        if not inside.any():
            return nothing
        pts, lab = pts[inside], lab[inside]
        rc = self.grid.world_to_cell(pts[:, :2])
        cols = self.grid.shape[1]
        cells = rc[:, 0] * cols + rc[:, 1]
        self._append(cells, pts[:, 2], lab)
        touched, received = np.unique(cells, return_counts=True)
        self._recompute(touched, received)
        window = self._refill(touched)
        return FusionUpdate(points=len(pts), cells=touched, window=window)

    # ---- point store ------------------------------------------------------------------
    def _append(self, cells: np.ndarray, z: np.ndarray, lab: np.ndarray) -> None:
        need = self._used + len(cells)
        if need > len(self._z):
            if self._used > 2 * self._live:  # mostly dropped points: compact first
                self._z, self._lab, self._next, self._used = _compact(
                    self._head, self._next, self._z, self._lab,
                    max(_MIN_CAPACITY, 2 * (self._live + len(cells))))
            if self._used + len(cells) > len(self._z):
                cap = max(_MIN_CAPACITY, 2 * len(self._z), self._used + len(cells))
                self._z = _grow(self._z, cap)
                self._lab = _grow(self._lab, cap)
                self._next = _grow(self._next, cap)
        self._used = _link(cells, z, lab, self._head, self._next, self._z, self._lab, self._used)

    def _recompute(self, touched: np.ndarray, received: np.ndarray) -> None:
        local, z, lab, held = _gather(touched, self._head, self._next, self._z, self._lab,
                                      self.params.max_points_per_cell)
        self._live += int(held.sum()) - int(self._stored[touched].sum())
        self._stored[touched] = held
        elev, label, _ = project_median_rank(local, z, lab, len(touched))
        n = held.astype(np.float64)
        mean = np.bincount(local, z, len(touched)) / n
        var = np.bincount(local, z * z, len(touched)) / n - mean * mean
        r, c = np.divmod(touched, self.grid.shape[1])
        self._measured[r, c] = elev
        self._measured_label[r, c] = label.astype(np.uint8)
        g = self.grid
        g[COUNT][r, c] += received.astype(np.float32)
        g[SPREAD][r, c] = np.sqrt(np.maximum(var, 0.0)).astype(np.float32)
        g[ELEVATION][r, c] = elev
        g[LABEL][r, c] = label

    def _refill(self, touched: np.ndarray) -> tuple[int, int, int, int]:
        """IDW-refill the unknown cells within the fill radius of the touched cells."""
        rows, cols = self.grid.shape
        r, c = np.divmod(touched, cols)
        idw = self.params.idw
        margin = 0 if idw is None else int(math.ceil(idw.radius_m / self.grid.resolution))
        inner = (max(int(r.min()) - margin, 0), min(int(r.max()) + 1 + margin, rows),
                 max(int(c.min()) - margin, 0), min(int(c.max()) + 1 + margin, cols))
        if idw is None:
            return inner
        outer = (max(inner[0] - margin, 0), min(inner[1] + margin, rows),
                 max(inner[2] - margin, 0), min(inner[3] + margin, cols))
        so = np.s_[outer[0]:outer[1], outer[2]:outer[3]]
        filled, lab = idw_fill(self._measured[so], self.grid.resolution, idw,
                               self._measured_label[so])
        a, b = inner[0] - outer[0], inner[2] - outer[2]
        sub = np.s_[a:a + inner[1] - inner[0], b:b + inner[3] - inner[2]]
        si = np.s_[inner[0]:inner[1], inner[2]:inner[3]]
        self.grid[ELEVATION][si] = filled[sub]
        self.grid[LABEL][si] = lab[sub]
        return inner


def _grow(a: np.ndarray, capacity: int) -> np.ndarray:
    out = np.empty(capacity, a.dtype)
    out[:len(a)] = a
    return out


@nb.njit(cache=True, nogil=True)
def _link(cells, z, lab, head, nxt, zbuf, lbuf, used):
    """Push each point on the front of its cell's list; returns the new fill level."""
    for i in range(cells.shape[0]):
        k = used + i
        zbuf[k] = z[i]
        lbuf[k] = lab[i]
        nxt[k] = head[cells[i]]
        head[cells[i]] = k
    return used + cells.shape[0]


@nb.njit(cache=True, nogil=True)
def _gather(touched, head, nxt, zbuf, lbuf, cap):
    """The newest ``cap`` points of each touched cell (older ones are unlinked).

    Returns the local cell index (into ``touched``), height and label of every point
    held, and the number held per touched cell.
    """
    n = touched.shape[0]
    held = np.zeros(n, np.int64)
    for j in range(n):
        k = head[touched[j]]
        m = 0
        last = -1
        while k >= 0 and m < cap:
            m += 1
            last = k
            k = nxt[k]
        if last >= 0:
            nxt[last] = -1
        held[j] = m
    total = 0
    for j in range(n):
        total += held[j]
    local = np.empty(total, np.int64)
    z = np.empty(total, np.float64)
    lab = np.empty(total, np.uint8)
    q = 0
    for j in range(n):
        k = head[touched[j]]
        while k >= 0:
            local[q] = j
            z[q] = zbuf[k]
            lab[q] = lbuf[k]
            q += 1
            k = nxt[k]
    return local, z, lab, held


@nb.njit(cache=True, nogil=True)
def _compact(head, nxt, zbuf, lbuf, capacity):
    """Copy the linked points into fresh buffers, each cell contiguous, newest last."""
    z = np.empty(capacity, np.float64)
    lab = np.empty(capacity, np.uint8)
    new_next = np.empty(capacity, np.int64)
    base = 0
    for c in range(head.shape[0]):
        k = head[c]
        if k < 0:
            continue
        m = 0
        while k >= 0:
            m += 1
            k = nxt[k]
        k = head[c]
        q = base + m - 1
        while k >= 0:
            z[q] = zbuf[k]
            lab[q] = lbuf[k]
            new_next[q] = q - 1 if q > base else -1
            q -= 1
            k = nxt[k]
        head[c] = base + m - 1
        base += m
    return z, lab, new_next, base
