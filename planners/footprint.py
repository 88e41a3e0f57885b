"""Rover footprint collision check against impassable cells.

The footprint is a rectangle (length along the heading, width across it) centred on
the pose. A pose collides when a grid cell the rectangle touches is impassable
(cost >= 1) or lies off the map. Three levels, cheapest first:

1. a lower bound on the distance to the nearest impassable cell (Euclidean distance
   transform of a coarse max-pooled grid): a pose whose circumscribed circle is clear
   is free (most poses on open ground), and so is one whose two discs covering the
   front and rear halves of the rectangle are clear;
2. the same rectangle on the coarse max-pooled grid: clear there means clear;
3. the rectangle on the map grid, read only in the map rows of the coarse rows that
   level 2 found blocked (an impassable cell the rectangle touches lies in a blocked
   block the coarse rectangle touches, so no other row can hold one).

Levels 2 and 3 read, for the pose's yaw bin (``footprint_yaw_bins`` of them), a
precomputed table of the column span the rectangle covers in each row around the
centre cell, and finds an impassable cell in that span in O(1) from a per-row table
of the next impassable column. The tables are built for the rectangle grown by half a
cell diagonal and by the largest displacement a yaw error of half a bin causes, so
every check is conservative: the map-grid level over-approximates the rectangle by
about two cells at most (one cell's growth plus the cells it touches).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .distance import edt


class SpanTable(NamedTuple):
    """Row spans of the footprint on one grid: for yaw bin k and row offset ``dr``
    (``-rows_half .. rows_half``), columns ``c0[k, dr + rows_half] .. c1[...]`` around
    the centre cell are covered (``c0 > c1``: none). ``c0``, ``c1`` (yaw bins,
    2 rows_half + 1) int32, in cells."""

    c0: np.ndarray
    c1: np.ndarray
    rows_half: int


class ObstacleIndex(NamedTuple):
    """Precomputed obstacle structures of one cost map.

    ``next_col`` (rows, cols + 1) int16 or int32: the first impassable column at or after
    column c in row r (``cols`` when none); ``coarse_next`` the same on the grid
    max-pooled by ``block`` (a block reaching past the map counts as impassable).
    ``free_radius_m`` (coarse shape) float32: a lower bound, metres, on the distance from
    any point of a coarse cell to the nearest impassable cell or the map border.
    """

    next_col: np.ndarray
    coarse_next: np.ndarray
    free_radius_m: np.ndarray
    block: int


@njit(cache=True)
def _fill_next(cost: np.ndarray, out: np.ndarray) -> np.ndarray:
    rows, cols = cost.shape
    for r in range(rows):
        nxt = cols
        out[r, cols] = cols
        for c in range(cols - 1, -1, -1):
            if cost[r, c] >= 1.0:
                nxt = c
            out[r, c] = nxt
    return out


def _next_col(blocked: np.ndarray) -> np.ndarray:
    """Next impassable column per row of ``blocked`` (cost-like: >= 1 is impassable)."""
    rows, cols = blocked.shape
    dtype = np.int16 if cols < np.iinfo(np.int16).max else np.int32
    return _fill_next(blocked, np.empty((rows, cols + 1), dtype=dtype))


@njit(cache=True)
def any_impassable(cost: np.ndarray, block: int) -> np.ndarray:
    """1.0 where a block holds an impassable cell, else 0.0 (float32, cost-like)."""
    rows, cols = cost.shape
    br, bc = (rows + block - 1) // block, (cols + block - 1) // block
    out = np.zeros((br, bc), dtype=np.float32)
    for i in range(br):
        for r in range(i * block, min((i + 1) * block, rows)):
            for j in range(bc):
                if out[i, j] == 0.0:
                    for c in range(j * block, min((j + 1) * block, cols)):
                        if cost[r, c] >= 1.0:
                            out[i, j] = 1.0
                            break
    return out


def build_obstacle_index(cost: np.ndarray, resolution: float, cell_m: float) -> ObstacleIndex:
    """Obstacle structures of ``cost`` (rows, cols) float32, 1 = impassable; ``cell_m``
    is the side of the coarse cells, metres."""
    block = max(1, int(round(cell_m / resolution)))
    coarse = any_impassable(cost, block)
    # a last block row or column that reaches past the map holds off-map cells, which
    # are impassable; and a ring of blocked cells around the map: the border is an obstacle
    rows, cols = cost.shape
    if rows % block:
        coarse[-1, :] = 1.0
    if cols % block:
        coarse[:, -1] = 1.0
    padded = np.pad(coarse < 1.0, 1, constant_values=False)
    dist_cells = edt(padded)[1:-1, 1:-1]
    free = ((dist_cells - math.sqrt(2.0)) * block * resolution).astype(np.float32)
    return ObstacleIndex(next_col=_next_col(cost), coarse_next=_next_col(coarse),
                         free_radius_m=free, block=block)


@njit(cache=True)
def _span_in_band(us: np.ndarray, vs: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """u extent (umin, umax) of the convex polygon (us, vs) inside the band lo <= v <= hi."""
    umin, umax = np.inf, -np.inf
    n = us.shape[0]
    for k in range(n):
        pu, pv = us[k], vs[k]
        qu, qv = us[(k + 1) % n], vs[(k + 1) % n]
        dv = qv - pv
        if dv == 0.0:
            if lo <= pv <= hi:
                umin = min(umin, pu, qu)
                umax = max(umax, pu, qu)
            continue
        t0, t1 = (lo - pv) / dv, (hi - pv) / dv
        if t0 > t1:
            t0, t1 = t1, t0
        t0, t1 = max(t0, 0.0), min(t1, 1.0)
        if t0 <= t1:
            ua, ub = pu + t0 * (qu - pu), pu + t1 * (qu - pu)
            umin = min(umin, ua, ub)
            umax = max(umax, ua, ub)
    return umin, umax


@njit(cache=True)
def _span_tables(half_len: float, half_wid: float, n_yaw: int,
                 rows_half: int) -> tuple[np.ndarray, np.ndarray]:
    """Spans (in cells, centre cell = 0) of the rectangle (half extents in cells)."""
    c0 = np.ones((n_yaw, 2 * rows_half + 1), dtype=np.int32)
    c1 = np.zeros((n_yaw, 2 * rows_half + 1), dtype=np.int32)
    us, vs = np.empty(4), np.empty(4)
    for k in range(n_yaw):
        th = 2.0 * math.pi * k / n_yaw
        au, av = half_len * math.cos(th), half_len * math.sin(th)
        bu, bv = -half_wid * math.sin(th), half_wid * math.cos(th)
        us[0], vs[0] = au + bu, av + bv
        us[1], vs[1] = -au + bu, -av + bv
        us[2], vs[2] = -au - bu, -av - bv
        us[3], vs[3] = au - bu, av - bv
        for i in range(2 * rows_half + 1):
            dr = i - rows_half
            umin, umax = _span_in_band(us, vs, dr - 0.5, dr + 0.5)
            if umin <= umax:
                c0[k, i] = math.ceil(umin - 0.5)
                c1[k, i] = math.floor(umax + 0.5)
    return c0, c1


def span_table(half_len_m: float, half_wid_m: float, cell_m: float, n_yaw: int) -> SpanTable:
    """Conservative row spans of the rectangle on a grid of ``cell_m`` metres, for a
    centre anywhere in its cell and a yaw within half a bin of the bin centre."""
    radius = math.hypot(half_len_m, half_wid_m)
    grow = cell_m * math.sqrt(0.5) + radius * math.sin(math.pi / n_yaw)
    hl, hw = (half_len_m + grow) / cell_m, (half_wid_m + grow) / cell_m
    rows_half = int(math.ceil(math.hypot(hl, hw) + 0.5))
    c0, c1 = _span_tables(hl, hw, n_yaw, rows_half)
    return SpanTable(c0=c0, c1=c1, rows_half=rows_half)


@njit(cache=True, inline="always")
def _row_hits(next_col: np.ndarray, c0: np.ndarray, c1: np.ndarray, k: int, i: int,
              r: int, cj: int) -> bool:
    """True when row ``r`` of the span table (yaw bin k, table row i) around column cj
    leaves the map or holds an impassable cell."""
    a, b = c0[k, i], c1[k, i]
    if a > b:
        return False
    a += cj
    b += cj
    if r < 0 or r >= next_col.shape[0] or a < 0 or b >= next_col.shape[1] - 1:
        return True
    return next_col[r, a] <= b


@njit(cache=True, inline="always")
def _table_hits(next_col: np.ndarray, coarse_next: np.ndarray, block: int,
                f0: np.ndarray, f1: np.ndarray, f_half: int,
                k0: np.ndarray, k1: np.ndarray, k_half: int, k: int, ci: int, cj: int,
                bi: int, bj: int) -> bool:
    """The rectangle of yaw bin k centred in map cell (ci, cj), coarse cell (bi, bj), on
    the span tables: a coarse row whose span holds a blocked block (or leaves the map)
    has its ``block`` map rows read; no other map row can hold an impassable cell the
    rectangle touches, since both tables cover it."""
    for i in range(2 * k_half + 1):
        br = bi + i - k_half
        if not _row_hits(coarse_next, k0, k1, k, i, br, bj):
            continue
        lo = max(br * block - ci + f_half, 0)
        hi = min((br + 1) * block - ci + f_half, 2 * f_half + 1)
        for fi in range(lo, hi):
            if _row_hits(next_col, f0, f1, k, fi, ci + fi - f_half, cj):
                return True
    return False


def disc_cover(half_len_m: float, half_wid_m: float) -> tuple[float, float]:
    """(offset along the heading, radius), metres, of the two discs centred at
    +-offset that cover the rectangle of these half extents: each covers one half."""
    return half_len_m / 2, math.hypot(half_len_m / 2, half_wid_m)


@njit(cache=True, inline="always")
def _disc_clear(x: float, y: float, r: float, resolution: float, ox: float, oy: float,
                free_radius: np.ndarray, block: int, rows: int, cols: int) -> bool:
    """True when the disc of radius r (metres) at (x, y) is surely free."""
    u, v = (x - ox) / resolution, (y - oy) / resolution
    if u < 0.0 or v < 0.0 or u >= cols or v >= rows:
        return False
    return free_radius[int(v) // block, int(u) // block] > r


class Footprint(NamedTuple):
    """The rover's footprint on one map: ``radius`` the circumscribed radius, metres;
    ``disc_offset`` and ``disc_radius`` the two covering discs of :func:`disc_cover`,
    metres; ``obstacles`` the map's :class:`ObstacleIndex`; ``fine`` and ``coarse`` the
    :func:`span_table` of the map grid and of the coarse grid of ``obstacles.block``
    cells."""

    radius: float
    disc_offset: float
    disc_radius: float
    obstacles: ObstacleIndex
    fine: SpanTable
    coarse: SpanTable


@njit(cache=True, inline="always")
def footprint_collides(x: float, y: float, yaw: float, res: float, ox: float, oy: float,
                       fp: Footprint) -> bool:
    """True when the footprint ``fp`` at pose (x, y, yaw), metres and radians, may touch
    an impassable cell or leave the map of ``fp.obstacles``, whose cells are ``res``
    metres with cell (0, 0) at (ox, oy)."""
    ob, fine, coarse = fp.obstacles, fp.fine, fp.coarse
    next_col, free_radius, block = ob.next_col, ob.free_radius_m, ob.block
    rows, cols = next_col.shape[0], next_col.shape[1] - 1
    u, v = (x - ox) / res, (y - oy) / res
    if u < 0.0 or v < 0.0 or u >= cols or v >= rows:
        return True
    ci, cj = int(v), int(u)
    bi, bj = ci // block, cj // block
    if free_radius[bi, bj] > fp.radius:
        return False
    if next_col[ci, cj] == cj:
        return True
    ax, ay = fp.disc_offset * math.cos(yaw), fp.disc_offset * math.sin(yaw)
    r = fp.disc_radius
    if (_disc_clear(x + ax, y + ay, r, res, ox, oy, free_radius, block, rows, cols)
            and _disc_clear(x - ax, y - ay, r, res, ox, oy, free_radius, block, rows, cols)):
        return False
    n_yaw = fine.c0.shape[0]
    k = int(round(yaw * (n_yaw / (2.0 * math.pi)))) % n_yaw
    return _table_hits(next_col, ob.coarse_next, block, fine.c0, fine.c1,
                       fine.rows_half, coarse.c0, coarse.c1, coarse.rows_half, k, ci, cj,
                       bi, bj)
