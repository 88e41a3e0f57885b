"""Terrain features of a 2.5D elevation map: slope, roughness and step (paper eqs 2-10).

For every cell a plane ``z = a0 x + a1 y + a2`` is fitted by least squares to the
known cells of the ``window x window`` neighbourhood centred on it (eqs 3-6), then

* slope (eq 7): ``acos(1 / sqrt(a0^2 + a1^2 + 1))``, computed as the equivalent
  ``atan(sqrt(a0^2 + a1^2))`` which keeps its precision near 0;
* roughness (eqs 8-9): RMS of the perpendicular distances of the window's cells to
  the plane;
* step H (eq 10): maximum minus minimum elevation in the window.

The sums of the normal equations are sliding-window moments, updated in O(1) per
cell whatever the window size, in coordinates centred on each window (cell
offsets, float64), so there is no cancellation of large absolute coordinates.
The window moments are recomputed from scratch every few rows to stop rounding
drift. Unknown cells (NaN) are left out of the fit; cells outside the map count
as unknown. A cell is ``valid`` when it is known itself, its window holds at
least ``min_valid_fraction`` known cells and those cells are not collinear.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from marstta.core.grid import ELEVATION, ROUGHNESS, SLOPE, STEP, GridMap
from marstta.core.validation import grid_array, odd_window, positive, unit_interval

from .params import TTAParams

#: Rows between exact recomputations of the vertical window moments.
_REFRESH_ROWS = 64

#: Relative determinant below which a window's cells count as collinear.
_DEGENERATE_DET = 1e-9


@dataclass(frozen=True)
class TerrainFeatures:
    """Per-cell terrain features, each of shape ``(rows, cols)``.

    Attributes
    ----------
    slope_deg : float32, slope of the fitted plane in degrees (NaN where not valid).
    roughness_m : float32, RMS distance of the window's cells to the plane, metres.
    step_m : float32, max minus min elevation in the window, metres.
    valid : bool, True where the features rest on enough known cells.
    window : window side in cells used to compute them.
    resolution : cell side in metres.
    """

    slope_deg: np.ndarray
    roughness_m: np.ndarray
    step_m: np.ndarray
    valid: np.ndarray
    window: int
    resolution: float

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the feature arrays."""
        return self.valid.shape


def terrain_features(
    elevation: np.ndarray,
    resolution: float,
    window: int | None = None,
    params: TTAParams | None = None,
) -> TerrainFeatures:
    """Slope, roughness and step of every cell of ``elevation``.

    Parameters
    ----------
    elevation : (rows, cols) heights in metres, NaN for unknown cells.
    resolution : cell side in metres.
    window : window side in cells (odd, >= 3); defaults to
        ``params.window_cells(resolution)``.
    params : analysis parameters (``min_valid_fraction`` is used here).

    Returns
    -------
    TerrainFeatures with arrays of the shape of ``elevation``; features of cells
    that are not valid are NaN.
    """
    params = TTAParams() if params is None else params
    z = grid_array("elevation", elevation)
    res = positive("resolution", resolution)
    w = odd_window("window", params.window_cells(res) if window is None else window)
    min_frac = unit_interval("min_valid_fraction", params.min_valid_fraction)
    z = np.ascontiguousarray(z, dtype=np.float64 if z.dtype == np.float64 else np.float32)
    min_count = max(3, int(np.ceil(min_frac * w * w)))
    ref = _reference_height(z)
    slope, rough, valid = _plane_fit_features(z, ref, w // 2, res, min_count)
    step = _window_range(z, ref, w)
    np.copyto(step, np.float32(np.nan), where=~valid)
    return TerrainFeatures(slope, rough, step, valid, w, res)


@nb.njit(cache=True, nogil=True, inline="always")
def _fmax(a, b):
    """Max of two non-NaN floats (a plain compare, which compiles to one instruction)."""
    return a if a > b else b


@nb.njit(cache=True, nogil=True, inline="always")
def _fmin(a, b):
    """Min of two non-NaN floats."""
    return a if a < b else b


def window_range(elevation: np.ndarray, window: int) -> np.ndarray:
    """Max minus min of the known cells in each ``window x window`` neighbourhood.

    NaN cells are ignored; a neighbourhood with no known cell gives NaN.
    Van Herk / Gil-Werman running extrema, rows then columns: O(1) per cell for
    any window. Returns float32 of the shape of ``elevation``.
    """
    z = np.ascontiguousarray(elevation, dtype=np.float64)
    return _window_range(z, _reference_height(z), odd_window("window", window))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _window_range(z, ref, w):
    """Range of ``z`` over every window (float32), computed on ``z - ref``."""
    rows, cols = z.shape
    h = w // 2
    hmax = np.empty((rows, cols), np.float32)
    hmin = np.empty((rows, cols), np.float32)
    npad = ((cols + 2 * h + w - 1) // w) * w
    fmax = np.empty(npad, np.float32)
    fmin = np.empty(npad, np.float32)
    bmax = np.empty(npad, np.float32)
    bmin = np.empty(npad, np.float32)
    xmax = np.full(npad, -np.inf, np.float32)  # padded row, neutral outside the map
    xmin = np.full(npad, np.inf, np.float32)
    for r in range(rows):  # along each row, all in cache
        for c in range(cols):
            v = np.float32(z[r, c] - ref)
            xmax[h + c] = v if v == v else -np.inf
            xmin[h + c] = v if v == v else np.inf
        for base in range(0, npad, w):
            fmax[base] = xmax[base]
            fmin[base] = xmin[base]
            a = xmax[base]
            b = xmin[base]
            for p in range(base + 1, base + w):
                a = _fmax(a, xmax[p])
                b = _fmin(b, xmin[p])
                fmax[p] = a
                fmin[p] = b
            last = base + w - 1
            bmax[last] = xmax[last]
            bmin[last] = xmin[last]
            a = xmax[last]
            b = xmin[last]
            for p in range(last - 1, base - 1, -1):
                a = _fmax(a, xmax[p])
                b = _fmin(b, xmin[p])
                bmax[p] = a
                bmin[p] = b
        for c in range(cols):  # window c-h..c+h = padded c..c+2h
            hmax[r, c] = _fmax(bmax[c], fmax[c + 2 * h])
            hmin[r, c] = _fmin(bmin[c], fmin[c + 2 * h])
    return _column_range(hmax, hmin, w)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _column_range(hmax, hmin, w):
    """Running extrema over ``w`` rows, one block of ``w`` padded rows at a time.

    For padded row ``a`` the window ``a..a+w-1`` is the suffix of ``a``'s block
    joined with the prefix of the next block, so only two blocks are kept.
    """
    rows, cols = hmax.shape
    h = w // 2
    out = np.empty((rows, cols), np.float32)
    smax = np.empty((w, cols), np.float32)  # suffix extrema of the current block
    smin = np.empty((w, cols), np.float32)
    pmax = np.empty((w, cols), np.float32)  # prefix extrema of the next block
    pmin = np.empty((w, cols), np.float32)
    nblocks = (rows + 2 * h + w - 1) // w
    for k in range(nblocks):
        base = k * w
        for q in range(w - 1, -1, -1):
            r = base + q - h
            inside = 0 <= r < rows
            for c in range(cols):
                vmax = hmax[r, c] if inside else -np.inf
                vmin = hmin[r, c] if inside else np.inf
                if q < w - 1:
                    vmax = _fmax(vmax, smax[q + 1, c])
                    vmin = _fmin(vmin, smin[q + 1, c])
                smax[q, c] = vmax
                smin[q, c] = vmin
        for q in range(w - 1):
            r = base + w + q - h
            inside = 0 <= r < rows
            for c in range(cols):
                vmax = hmax[r, c] if inside else -np.inf
                vmin = hmin[r, c] if inside else np.inf
                if q > 0:
                    vmax = _fmax(vmax, pmax[q - 1, c])
                    vmin = _fmin(vmin, pmin[q - 1, c])
                pmax[q, c] = vmax
                pmin[q, c] = vmin
        for q in range(w):
            r = base + q  # output row whose padded window starts at base + q
            if r >= rows:
                break
            for c in range(cols):
                vmax = smax[q, c]
                vmin = smin[q, c]
                if q > 0:
                    vmax = _fmax(vmax, pmax[q - 1, c])
                    vmin = _fmin(vmin, pmin[q - 1, c])
                d = vmax - vmin
                out[r, c] = d if d == d and d < np.inf else np.nan
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _vertical_moments_exact(z, ref, i, h, vm0, vm1, vm2, vz0, vz1, vzz):
    """Vertical moments of rows ``i-h..i+h`` for every column, summed from scratch."""
    rows, cols = z.shape
    vm0[:] = 0.0
    vm1[:] = 0.0
    vm2[:] = 0.0
    vz0[:] = 0.0
    vz1[:] = 0.0
    vzz[:] = 0.0
    for t in range(-h, h + 1):
        r = i + t
        if r < 0 or r >= rows:
            continue
        for c in range(cols):
            v = z[r, c] - ref
            if v == v:  # known
                vm0[c] += 1.0
                vm1[c] += t
                vm2[c] += t * t
                vz0[c] += v
                vz1[c] += t * v
                vzz[c] += v * v


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _slide_vertical(z, ref, i, h, vm0, vm1, vm2, vz0, vz1, vzz):
    """Move the vertical moments from window centre row ``i`` to ``i + 1``.

    With ``out`` the leaving row (offset -h) and ``inn`` the entering one (offset
    h+1 before the shift), for each moment sequence:
    ``M0' = M0 - out + inn``; ``M1' = M1 + h out + (h+1) inn - M0'``;
    ``M2' = M2 - h^2 out + (h+1)^2 inn - 2 (M1 + h out + (h+1) inn) + M0'``.
    """
    rows, cols = z.shape
    r_out = i - h
    r_in = i + h + 1
    has_out = r_out >= 0
    has_in = r_in < rows
    hp = h + 1.0
    for c in range(cols):
        mo = 0.0
        zo = 0.0
        mi = 0.0
        zi = 0.0
        if has_out:
            v = z[r_out, c] - ref
            if v == v:
                mo = 1.0
                zo = v
        if has_in:
            v = z[r_in, c] - ref
            if v == v:
                mi = 1.0
                zi = v
        # mask moments (exact integers)
        s1 = vm1[c] + h * mo + hp * mi
        m0 = vm0[c] - mo + mi
        vm2[c] = vm2[c] - h * h * mo + hp * hp * mi - 2.0 * s1 + m0
        vm1[c] = s1 - m0
        vm0[c] = m0
        # height moments
        s1 = vz1[c] + h * zo + hp * zi
        z0 = vz0[c] - zo + zi
        vz1[c] = s1 - z0
        vz0[c] = z0
        vzz[c] = vzz[c] - zo * zo + zi * zi


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _slide_row(h, f0, f1, f2, out, k, second_moment):
    """Window sums along one row of a vertical moment triple, for every column.

    For u in -h..h over columns inside the row, writes ``out[k, j] = sum f0[j+u]``,
    ``out[k+1, j] = sum u f0[j+u]``, ``out[k+3, j] = sum f1[j+u]``,
    ``out[k+4, j] = sum u f1[j+u]``, ``out[k+5, j] = sum f2[j+u]`` and, when
    ``second_moment``, ``out[k+2, j] = sum u^2 f0[j+u]``. The recurrences are those
    of :func:`_slide_vertical`, ordered so that each loop-carried chain is short.
    """
    cols = f0.shape[0]
    hp = h + 1.0
    h2 = float(h * h)
    hp2 = hp * hp
    a0 = a1 = a2 = b0 = b1 = c0 = 0.0
    for t in range(0, min(h, cols - 1) + 1):  # window of column 0: columns 0..h
        a0 += f0[t]
        a1 += t * f0[t]
        a2 += t * t * f0[t]
        b0 += f1[t]
        b1 += t * f1[t]
        c0 += f2[t]
    for j in range(cols):
        out[k, j] = a0
        out[k + 1, j] = a1
        out[k + 3, j] = b0
        out[k + 4, j] = b1
        out[k + 5, j] = c0
        if second_moment:
            out[k + 2, j] = a2
        # column j - h leaves (o), column j + h + 1 enters (i)
        co = j - h
        ci = j + h + 1
        o0 = f0[co] if co >= 0 else 0.0
        o1 = f1[co] if co >= 0 else 0.0
        o2 = f2[co] if co >= 0 else 0.0
        i0 = f0[ci] if ci < cols else 0.0
        i1 = f1[ci] if ci < cols else 0.0
        i2 = f2[ci] if ci < cols else 0.0
        if second_moment:
            a2 = a2 + (a0 - 2.0 * a1) + (h2 * i0 - hp2 * o0)
        a1 = (a1 - a0) + (hp * o0 + h * i0)
        a0 = a0 + (i0 - o0)
        b1 = (b1 - b0) + (hp * o1 + h * i1)
        b0 = b0 + (i1 - o1)
        c0 = c0 + (i2 - o2)


_TAN_PI_12 = 0.2679491924311227  # tan(15 deg)
_RAD2DEG = 180.0 / np.pi
_SQRT3 = 1.7320508075688772


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _atan_nonneg(t):
    """arctan(t) for t >= 0, branch-free so that loops calling it vectorise.

    Reduction: t > 1 -> pi/2 - atan(1/t); x > tan(15 deg) -> pi/6 + atan((x sqrt3 - 1) /
    (x + sqrt3)); then |y| <= tan(15 deg) and the Taylor series to y^19 is exact to
    1e-12 rad (the first omitted term is y^21 / 21 < 5e-14).
    """
    big = t > 1.0
    x = 1.0 / t if big else t
    far = x > _TAN_PI_12
    y = (x * _SQRT3 - 1.0) / (x + _SQRT3) if far else x
    y2 = y * y
    p = -1.0 / 19.0
    p = p * y2 + 1.0 / 17.0
    p = p * y2 - 1.0 / 15.0
    p = p * y2 + 1.0 / 13.0
    p = p * y2 - 1.0 / 11.0
    p = p * y2 + 1.0 / 9.0
    p = p * y2 - 1.0 / 7.0
    p = p * y2 + 1.0 / 5.0
    p = p * y2 - 1.0 / 3.0
    a = y + y * y2 * p
    a = a + np.pi / 6.0 if far else a
    return np.pi / 2.0 - a if big else a


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _solve_row(z_row, m, full, vm0, vm1, vm2, cnt, u1, u2, res, min_count,
               slope_out, rough_out, valid_out):
    """Least-squares plane of each window of one row; branch-free so that it vectorises.

    ``m`` (12, cols) holds the window sums: 0 n, 1 su, 2 suu, 3 sv, 4 suv, 5 svv,
    6 sz, 7 suz, 9 svz, 11 szz, with u and v the column and row offsets from the
    window centre in cells. When ``full`` (no unknown cell in the row's windows),
    rows 0-5 are not filled: the mask sums are products of the vertical sums
    ``vm0``, ``vm1``, ``vm2`` (equal in every column) and the column offset sums
    ``cnt``, ``u1``, ``u2``. Writes slope (deg), roughness (m) and validity.
    """
    cols = z_row.shape[0]
    inv_res2 = 1.0 / (res * res)
    v0 = vm0[0]
    v1 = vm1[0]
    v2 = vm2[0]
    for j in range(cols):
        if full:
            n = v0 * cnt[j]
            su = v0 * u1[j]
            suu = v0 * u2[j]
            sv = v1 * cnt[j]
            suv = v1 * u1[j]
            svv = v2 * cnt[j]
        else:
            n = m[0, j]
            su = m[1, j]
            suu = m[2, j]
            sv = m[3, j]
            suv = m[4, j]
            svv = m[5, j]
        sz = m[6, j]
        inv_n = 1.0 / max(n, 1.0)
        cuu = suu - su * su * inv_n
        cvv = svv - sv * sv * inv_n
        cuv = suv - su * sv * inv_n
        cuz = m[7, j] - su * sz * inv_n
        cvz = m[9, j] - sv * sz * inv_n
        czz = m[11, j] - sz * sz * inv_n
        det = cuu * cvv - cuv * cuv
        ok = (z_row[j] == z_row[j]) & (n >= min_count) & (det > _DEGENERATE_DET * cuu * cvv) \
            & (det > 0.0)
        inv_det = 1.0 / (det if ok else 1.0)
        b0 = (cvv * cuz - cuv * cvz) * inv_det  # metres per cell along x
        b1 = (cuu * cvz - cuv * cuz) * inv_det  # metres per cell along y
        ssr = max(czz - b0 * cuz - b1 * cvz, 0.0)
        g2 = (b0 * b0 + b1 * b1) * inv_res2
        slope_out[j] = _atan_nonneg(np.sqrt(g2)) * _RAD2DEG if ok else np.nan
        rough_out[j] = np.sqrt(ssr * inv_n / (1.0 + g2)) if ok else np.nan
        valid_out[j] = ok


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _reference_height(z):
    """Mean of a sparse sample of the known cells (0 if none is known).

    Heights are taken relative to it, so that sums stay small and adding a constant
    height changes no feature.
    """
    rows, cols = z.shape
    total = 0.0
    count = 0
    stride = max(1, min(rows, cols) // 64)
    for r in range(0, rows, stride):
        for c in range(0, cols, stride):
            v = z[r, c]
            if v == v:
                total += v
                count += 1
    if count == 0:
        for r in range(rows):
            for c in range(cols):
                v = z[r, c]
                if v == v:
                    return v
        return 0.0
    return total / count


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _plane_fit_features(z, ref, h, res, min_count):
    """Slope (deg), roughness (m), both float32, and validity of every cell; see the module
    docstring.

    ``ref`` is subtracted from every height (see :func:`_reference_height`).
    """
    rows, cols = z.shape
    slope = np.empty((rows, cols), np.float32)
    rough = np.empty((rows, cols), np.float32)
    valid = np.empty((rows, cols), np.bool_)
    vm0 = np.empty(cols)
    vm1 = np.empty(cols)
    vm2 = np.empty(cols)
    vz0 = np.empty(cols)
    vz1 = np.empty(cols)
    vzz = np.empty(cols)
    sums = np.empty((12, cols))
    # per column: number, sum and sum of squares of the in-map column offsets
    cnt = np.zeros(cols)
    u1 = np.zeros(cols)
    u2 = np.zeros(cols)
    for j in range(cols):
        for u in range(max(-h, -j), min(h, cols - 1 - j) + 1):
            cnt[j] += 1.0
            u1[j] += u
            u2[j] += u * u
    for i in range(rows):
        if i % _REFRESH_ROWS == 0:
            _vertical_moments_exact(z, ref, i, h, vm0, vm1, vm2, vz0, vz1, vzz)
        rows_in_window = min(i + h, rows - 1) - max(i - h, 0) + 1.0
        full = True  # no unknown cell in this row's windows
        for c in range(cols):
            if vm0[c] != rows_in_window:
                full = False
                break
        if not full:
            _slide_row(h, vm0, vm1, vm2, sums, 0, True)
        _slide_row(h, vz0, vz1, vzz, sums, 6, False)
        _solve_row(z[i], sums, full, vm0, vm1, vm2, cnt, u1, u2, res, min_count,
                   slope[i], rough[i], valid[i])
        if i + 1 < rows and (i + 1) % _REFRESH_ROWS != 0:
            _slide_vertical(z, ref, i, h, vm0, vm1, vm2, vz0, vz1, vzz)
    return slope, rough, valid


def add_terrain_features(grid: GridMap, params: TTAParams | None = None) -> TerrainFeatures:
    """The terrain features of ``grid``'s ``elevation`` layer as a filter: the window is
    ``params.window_cells(grid.resolution)``; writes the ``slope_deg``, ``roughness_m``
    and ``step_m`` layers and returns the features (with their ``valid`` mask)."""
    f = terrain_features(grid[ELEVATION], grid.resolution, params=params)
    grid[SLOPE], grid[ROUGHNESS], grid[STEP] = f.slope_deg, f.roughness_m, f.step_m
    return f
