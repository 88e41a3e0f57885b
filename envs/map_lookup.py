"""The map lookups of a ``MarsTTA-v0`` step, each one numba pass: the egocentric map
patch of the observation and the layer values under the wheels.

Cells are looked up as :meth:`marstta.core.grid.GridMap.sample` does: the cell (nearest,
floor of the world coordinate over the resolution) under each point.

The patch is ``n`` x ``n`` cells of ``cell_m`` centred on the rover, row index along its
left (+y), column along its forward axis (+x). Channel 0 is the elevation relative to the
ground under the rover (m; 0 where the map has none or outside it), channel 1 the cost
(1 outside the map). A point-sampled patch reads the map cell under each patch cell's
centre; a pooled one averages ``k`` x ``k`` samples spread evenly over each patch cell,
``k = ceil(cell_m / map resolution)``, so that a coarse cell shows the share of costly
ground in it instead of one map cell's value (:data:`POOLED_PATCHES`).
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
def _cut(elevation, cost, resolution, ox, oy, x, y, c, s, ground_elevation, ground_resolution,
         gx, gy, dx, dy, sub, out):
    """``out`` (2, n, n): the mean over the samples at the rover-frame offsets
    ``(dx, dy)[i, j] + sub[k]`` (m) of each patch cell (i, j)."""
    row, col = _cell(ground_resolution, gx, gy, ground_elevation.shape, x, y)
    ground = ground_elevation[row, col] if row >= 0 else 0.0
    k = sub.shape[0]
    for i in range(dx.shape[0]):
        for j in range(dx.shape[1]):
            elev = 0.0
            price = 0.0
            for m in range(k):
                fx, fy = dx[i, j] + sub[m, 0], dy[i, j] + sub[m, 1]
                row, col = _cell(resolution, ox, oy, elevation.shape,
                                 x + c * fx - s * fy, y + s * fx + c * fy)
                if row >= 0:
                    e = elevation[row, col]
                    elev += 0.0 if math.isnan(e) else e - ground
                    price += cost[row, col]
                else:
                    price += 1.0
            out[0, i, j] = elev / k
            out[1, i, j] = price / k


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
#: cells, the coarse ``wide_map`` averages over them.
POOLED_PATCHES = {"local_map": False, "wide_map": True}


class MapPatch:
    """Cuts (2, ``cells``, ``cells``) float32 patches of ``cell_m`` metres, each cell the
    map cell under its centre, or with ``pooled`` the mean over the map cells it covers."""

    def __init__(self, cells: int, cell_m: float, pooled: bool = False) -> None:
        half = (np.arange(cells) - (cells - 1) / 2.0) * cell_m
        # offsets in the rover frame: forward along columns, left along rows
        self._dy, self._dx = np.meshgrid(half, half, indexing="ij")
        self.shape = (2, cells, cells)
        self.cell_m = float(cell_m)
        self.pooled = bool(pooled)
        self._sub: dict[float, np.ndarray] = {}  # sample offsets (k * k, 2) per map resolution

    @classmethod
    def observation(cls, key: str, cells: int, cell_m: float) -> MapPatch:
        """The patch of observation key ``key`` (:data:`POOLED_PATCHES`)."""
        return cls(cells, cell_m, POOLED_PATCHES[key])

    def _samples(self, resolution: float) -> np.ndarray:
        """(k * k, 2) offsets (m) of the samples within a patch cell on a map of
        ``resolution`` (m): its centre alone unless pooled."""
        if resolution not in self._sub:
            k = max(1, math.ceil(self.cell_m / resolution - 1e-9)) if self.pooled else 1
            u = ((np.arange(k) + 0.5) / k - 0.5) * self.cell_m
            fx, fy = np.meshgrid(u, u, indexing="ij")
            self._sub[resolution] = np.column_stack([fx.ravel(), fy.ravel()])
        return self._sub[resolution]

    def cut(self, grid: GridMap, x: float, y: float, yaw: float, ground: GridMap
            ) -> np.ndarray:
        """The patch of ``grid`` (its elevation and cost layers) for the rover at (``x``,
        ``y``) m heading ``yaw`` rad, elevations relative to ``ground``'s elevation under
        the rover (0 off that map; a Navcam map has none there, so the truth gives it)."""
        out = np.empty(self.shape, np.float32)
        _cut(grid[ELEVATION], grid[COST], float(grid.resolution), float(grid.origin[0]),
             float(grid.origin[1]), float(x), float(y), math.cos(yaw), math.sin(yaw),
             ground[ELEVATION], float(ground.resolution), float(ground.origin[0]),
             float(ground.origin[1]), self._dx, self._dy,
             self._samples(float(grid.resolution)), out)
        return out
