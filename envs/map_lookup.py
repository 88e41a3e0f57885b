"""The map lookups of a ``MarsTTA-v0`` step, each one numba pass: the egocentric map
patch of the observation and the layer values under the wheels.

Cells are looked up as :meth:`marstta.core.grid.GridMap.sample` does: the cell (nearest,
floor of the world coordinate over the resolution) under each point.

The patch is ``n`` x ``n`` cells of ``cell_m`` centred on the rover, row index along its
left (+y), column along its forward axis (+x). Channel 0 is the elevation relative to the
ground under the rover (m; 0 where the map has none or outside it), channel 1 the cost
(1 outside the map). A point-sampled patch reads the map cell under each patch cell's
centre; a pooled one (:data:`POOLED_PATCHES`) the mean over the ``k`` x ``k`` map cells
around it, ``k = round(cell_m / map resolution)`` (rows and columns ``[r - k // 2,
r - k // 2 + k)`` about the cell ``r`` under the centre, aligned with the map, not turned
with the rover), so that a coarse cell shows the share of costly ground in it instead of
one map cell's value; its sums come from summed-area tables of the map, built once per
map, so a pooled cell costs a few lookups whatever ``k``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from marstta.core.grid import COST, ELEVATION, GridMap


@njit(cache=True)
def _cell(resolution, ox, oy, shape, x, y):
    """(row, col) of the cell under (x, y), (-1, -1) outside a grid of ``shape``."""
    col = int(math.floor((x - ox) / resolution))
    row = int(math.floor((y - oy) / resolution))
    if 0 <= row < shape[0] and 0 <= col < shape[1]:
        return row, col
    return -1, -1


@njit(cache=True)
def _ground(ground_elevation, ground_resolution, gx, gy, x, y):
    """Elevation (m) of the ground map under (x, y), 0 off it."""
    row, col = _cell(ground_resolution, gx, gy, ground_elevation.shape, x, y)
    return ground_elevation[row, col] if row >= 0 else 0.0


@njit(cache=True)
def _cut(elevation, cost, resolution, ox, oy, x, y, c, s, ground_elevation, ground_resolution,
         gx, gy, dx, dy, out):
    ground = _ground(ground_elevation, ground_resolution, gx, gy, x, y)
    for i in range(dx.shape[0]):
        for j in range(dx.shape[1]):
            row, col = _cell(resolution, ox, oy, elevation.shape,
                             x + c * dx[i, j] - s * dy[i, j], y + s * dx[i, j] + c * dy[i, j])
            if row >= 0:
                e = elevation[row, col]
                out[0, i, j] = 0.0 if math.isnan(e) else e - ground
                out[1, i, j] = cost[row, col]
            else:
                out[0, i, j] = 0.0
                out[1, i, j] = 1.0


@njit(cache=True)
def _tables(elevation, cost):
    """(3, rows + 1, cols + 1) float64 summed-area tables of the known elevation (NaN as
    0), of the count of known elevations and of the cost: ``t[:, r, c]`` sums the cells
    above-left of (r, c), exclusive."""
    rows, cols = elevation.shape
    t = np.zeros((3, rows + 1, cols + 1))
    for r in range(rows):
        for c in range(cols):
            e = float(elevation[r, c])
            known = not math.isnan(e)
            t[0, r + 1, c + 1] = e if known else 0.0
            t[1, r + 1, c + 1] = 1.0 if known else 0.0
            t[2, r + 1, c + 1] = cost[r, c]
            for m in range(3):
                t[m, r + 1, c + 1] += t[m, r, c + 1] + t[m, r + 1, c] - t[m, r, c]
    return t


@njit(cache=True, inline="always")
def _box(t, r0, r1, c0, c1):
    """Sum of the cells [r0, r1) x [c0, c1) from the summed-area table ``t``."""
    return t[r1, c1] - t[r0, c1] - t[r1, c0] + t[r0, c0]


@njit(cache=True)
def _cut_pooled(tables, k, resolution, ox, oy, x, y, c, s, ground_elevation,
                ground_resolution, gx, gy, dx, dy, out):
    ground = _ground(ground_elevation, ground_resolution, gx, gy, x, y)
    rows, cols = tables.shape[1] - 1, tables.shape[2] - 1
    area = float(k * k)
    for i in range(dx.shape[0]):
        for j in range(dx.shape[1]):
            px = x + c * dx[i, j] - s * dy[i, j]
            py = y + s * dx[i, j] + c * dy[i, j]
            r0 = int(math.floor((py - oy) / resolution)) - k // 2
            c0 = int(math.floor((px - ox) / resolution)) - k // 2
            r1, c1 = min(max(r0 + k, 0), rows), min(max(c0 + k, 0), cols)
            r0, c0 = min(max(r0, 0), rows), min(max(c0, 0), cols)
            known = _box(tables[1], r0, r1, c0, c1)
            outside = area - (r1 - r0) * (c1 - c0)
            out[0, i, j] = (_box(tables[0], r0, r1, c0, c1) - ground * known) / area
            out[1, i, j] = (_box(tables[2], r0, r1, c0, c1) + outside) / area


@njit(cache=True)
def _values(layer, resolution, ox, oy, xy, fill, out):
    for k in range(xy.shape[0]):
        row, col = _cell(resolution, ox, oy, layer.shape, xy[k, 0], xy[k, 1])
        out[k] = layer[row, col] if row >= 0 else fill


def layer_values(grid: GridMap, name: str, xy: np.ndarray, fill: float) -> np.ndarray:
    """(K,) values of layer ``name`` under the points ``xy`` (K, 2), ``fill`` outside."""
    layer = grid[name]
    out = np.empty(len(xy), layer.dtype)
    _values(layer, float(grid.resolution), float(grid.origin[0]), float(grid.origin[1]),
            np.ascontiguousarray(xy, dtype=np.float64), fill, out)
    return out


#: The observation's map patches (keys of ``MarsTTA-v0``'s observation) and whether each
#: is pooled (True) or point-sampled: ``local_map`` reads the map cell under each of its
#: cells, the coarse ``wide_map`` the mean over them.
POOLED_PATCHES = {"local_map": False, "wide_map": True}


class MapPatch:
    """Cuts (2, ``cells``, ``cells``) float32 patches of ``cell_m`` metres, each cell the
    map cell under its centre, or with ``pooled`` the mean over the map cells around it
    (module docstring)."""

    def __init__(self, cells: int, cell_m: float, pooled: bool = False) -> None:
        half = (np.arange(cells) - (cells - 1) / 2.0) * cell_m
        # offsets in the rover frame: forward along columns, left along rows
        self._dy, self._dx = np.meshgrid(half, half, indexing="ij")
        self.shape = (2, cells, cells)
        self.cell_m = float(cell_m)
        self.pooled = bool(pooled)
        # the map whose summed-area tables are kept (a map is never changed in place: a
        # perception that changes makes a new GridMap), and the tables
        self._tabled: GridMap | None = None
        self._tables = np.zeros((3, 1, 1))

    @classmethod
    def observation(cls, key: str, cells: int, cell_m: float) -> MapPatch:
        """The patch of observation key ``key`` (:data:`POOLED_PATCHES`)."""
        return cls(cells, cell_m, POOLED_PATCHES[key])

    def cut(self, grid: GridMap, x: float, y: float, yaw: float, ground: GridMap
            ) -> np.ndarray:
        """The patch of ``grid`` (its elevation and cost layers) for the rover at (``x``,
        ``y``) m heading ``yaw`` rad, elevations relative to ``ground``'s elevation under
        the rover (0 off that map; a Navcam map has none there, so the truth gives it)."""
        out = np.empty(self.shape, np.float32)
        res, ox, oy = float(grid.resolution), float(grid.origin[0]), float(grid.origin[1])
        rover = (float(x), float(y), math.cos(yaw), math.sin(yaw), ground[ELEVATION],
                 float(ground.resolution), float(ground.origin[0]), float(ground.origin[1]),
                 self._dx, self._dy, out)
        if not self.pooled:
            _cut(grid[ELEVATION], grid[COST], res, ox, oy, *rover)
            return out
        if grid is not self._tabled:
            self._tables = _tables(grid[ELEVATION], grid[COST])
            self._tabled = grid
        _cut_pooled(self._tables, max(1, round(self.cell_m / res)), res, ox, oy, *rover)
        return out
