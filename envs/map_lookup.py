"""The map lookups of a ``MarsTTA-v0`` step, each one numba pass: the egocentric map
patch of the observation and the layer values under the wheels.

Cells are looked up as :meth:`marstta.core.grid.GridMap.sample` does: the cell (nearest,
floor of the world coordinate over the resolution) under each point.

The patch is ``n`` x ``n`` cells of ``cell_m`` centred on the rover, row index along its
left (+y), column along its forward axis (+x). Channel 0 is the elevation relative to the
ground under the rover (m; 0 where the map has none or outside it), channel 1 the cost
(1 outside the map).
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
         gx, gy, dx, dy, out):
    row, col = _cell(ground_resolution, gx, gy, ground_elevation.shape, x, y)
    ground = ground_elevation[row, col] if row >= 0 else 0.0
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


class MapPatch:
    """Cuts (2, ``cells``, ``cells``) float32 patches of ``cell_m`` metres."""

    def __init__(self, cells: int, cell_m: float) -> None:
        half = (np.arange(cells) - (cells - 1) / 2.0) * cell_m
        # offsets in the rover frame: forward along columns, left along rows
        self._dy, self._dx = np.meshgrid(half, half, indexing="ij")
        self.shape = (2, cells, cells)

    def cut(self, grid: GridMap, x: float, y: float, yaw: float, ground: GridMap
            ) -> np.ndarray:
        """The patch of ``grid`` (its elevation and cost layers) for the rover at (``x``,
        ``y``) m heading ``yaw`` rad, elevations relative to ``ground``'s elevation under
        the rover (0 off that map; a Navcam map has none there, so the truth gives it)."""
        out = np.empty(self.shape, np.float32)
        _cut(grid[ELEVATION], grid[COST], float(grid.resolution), float(grid.origin[0]),
             float(grid.origin[1]), float(x), float(y), math.cos(yaw), math.sin(yaw),
             ground[ELEVATION], float(ground.resolution), float(ground.origin[0]),
             float(ground.origin[1]), self._dx, self._dy, out)
        return out
