"""Exact Euclidean distance transform of a boolean grid, in numba.

Felzenszwalb and Huttenlocher's two passes: the distance to the nearest feature down
each column, then the lower envelope of parabolas along each row. The squared
distances are exact integers, so the result equals ``scipy.ndimage.
distance_transform_edt`` bit for bit, at several times its speed on the planners'
coarse grids (where it runs once per map).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def edt(mask: np.ndarray) -> np.ndarray:
    """Distance (rows, cols) float64, in cells, from each True cell of ``mask`` to the
    nearest False cell (0 on False cells; inf everywhere when there is none)."""
    rows, cols = mask.shape
    far = rows + cols + 1  # farther than any feature
    col_d = np.empty((rows, cols), dtype=np.int64)
    for c in range(cols):
        d = far
        for r in range(rows):
            d = 0 if not mask[r, c] else min(d + 1, far)
            col_d[r, c] = d
        d = far
        for r in range(rows - 1, -1, -1):
            d = 0 if not mask[r, c] else min(d + 1, far)
            col_d[r, c] = min(col_d[r, c], d)
    out = np.empty((rows, cols))
    site = np.empty(cols, dtype=np.int64)  # columns of the envelope's parabolas
    start = np.empty(cols + 1)  # where each parabola starts to be the lowest
    for r in range(rows):
        k = -1
        for q in range(cols):
            if col_d[r, q] >= far:
                continue
            fq = col_d[r, q] * col_d[r, q] + q * q
            s = -np.inf
            while k >= 0:
                p = site[k]
                s = (fq - col_d[r, p] * col_d[r, p] - p * p) / (2.0 * (q - p))
                if s > start[k]:
                    break
                k -= 1
            k += 1
            site[k] = q
            start[k] = s if k > 0 else -np.inf
            start[k + 1] = np.inf
        if k < 0:
            out[r, :] = np.inf
            continue
        j = 0
        for q in range(cols):
            while start[j + 1] < q:
                j += 1
            p = site[j]
            out[r, q] = math.sqrt((q - p) * (q - p) + col_d[r, p] * col_d[r, p])
    return out
