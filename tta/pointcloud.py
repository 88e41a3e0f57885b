"""Point cloud to 2.5D grid (paper sections 3.1 and 3.2).

Three steps, each a plain function over arrays:

* :func:`ransac_ground_filter`: noise rejection. The cloud is cut into square
  tiles; in each tile a ground plane is found by RANSAC (Fischler and Bolles,
  the paper's reference 34) among planes no steeper than ``max_ground_tilt_deg``,
  and points farther than ``ransac_distance_m`` from it are rejected (stereo
  mismatches floating above or sinking below the ground).
* :func:`voxel_downsample`: one point per voxel, the one nearest the voxel's
  centroid, so that each kept point is a real measurement with its own label.
* :func:`project_to_grid`: the section 3.2 rule. A cell with one point takes its
  height and label; with two, the higher point's; with more, the median height
  and the label of the point that holds it. For an even count the upper of the
  two middle points is taken, which is also the two-point rule, so the rule is
  "the point of rank n // 2 in ascending height" for every n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from marstta.core.classes import UNKNOWN_LABEL, check_labels
from marstta.core.grid import COUNT, ELEVATION, LABEL, GridMap
from marstta.core.validation import integer_at_least, positive


@dataclass(frozen=True)
class CloudFilterParams:
    """Noise filtering and downsampling of a point cloud.

    ``voxel_size_m`` 0.01: half a map cell at the paper's 0.02 m, so the grid keeps
    several points per cell to take the median of. ``ransac_tile_m`` 1.0: small
    enough that one plane approximates rough ground. ``ransac_distance_m`` 0.3:
    twice the Table 3 step threshold, so that real rocks are kept and only gross
    mismatches go. ``ransac_iterations`` 48 hypotheses per tile. Tiles with fewer
    than ``min_tile_points`` points are kept whole.
    """

    voxel_size_m: float = 0.01
    ransac_tile_m: float = 1.0
    ransac_distance_m: float = 0.3
    ransac_iterations: int = 48
    max_ground_tilt_deg: float = 45.0
    min_tile_points: int = 20

    def __post_init__(self) -> None:
        positive("voxel_size_m", self.voxel_size_m)
        positive("ransac_tile_m", self.ransac_tile_m)
        positive("ransac_distance_m", self.ransac_distance_m)
        tilt = positive("max_ground_tilt_deg", self.max_ground_tilt_deg)
        if tilt >= 90.0:
            raise ValueError(f"max_ground_tilt_deg must be < 90, got {tilt}")
        integer_at_least("ransac_iterations", self.ransac_iterations, 1)
        integer_at_least("min_tile_points", self.min_tile_points, 3)


def check_cloud(points: np.ndarray, labels: np.ndarray | None = None) -> tuple[np.ndarray,
                                                                               np.ndarray | None]:
    """Validate a cloud: ``points`` (N, 3) finite metres, ``labels`` (N,) class ids or None.

    Returns float64 points and uint8 labels (or None).
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {pts.shape}")
    if pts.dtype.kind not in "fiu":
        raise ValueError(f"points must be numeric, got dtype {pts.dtype}")
    pts = pts.astype(np.float64, copy=False)
    if not np.isfinite(pts).all():
        raise ValueError("points hold NaN or infinite coordinates; drop invalid pixels first")
    if labels is None:
        return pts, None
    lab = np.asarray(labels)
    if lab.shape != (pts.shape[0],):
        raise ValueError(f"labels must have shape ({pts.shape[0]},), got {lab.shape}")
    check_labels(lab)
    return pts, lab.astype(np.uint8, copy=False)


def ransac_ground_filter(
    points: np.ndarray,
    rng: np.random.Generator,
    params: CloudFilterParams | None = None,
) -> np.ndarray:
    """Boolean mask (N,) of the points kept by the tiled RANSAC ground filter.

    ``points`` (N, 3) world metres; ``rng`` draws the RANSAC samples.
    """
    params = CloudFilterParams() if params is None else params
    pts, _ = check_cloud(points)
    if pts.shape[0] == 0:
        return np.zeros(0, bool)
    tile = np.floor((pts[:, :2] - pts[:, :2].min(axis=0)) / params.ransac_tile_m).astype(np.int64)
    tile_id = tile[:, 1] * (tile[:, 0].max() + 1) + tile[:, 0]
    _, tile_id = np.unique(tile_id, return_inverse=True)
    n_tiles = int(tile_id.max()) + 1
    draws = rng.random((n_tiles, params.ransac_iterations, 3))
    min_nz = np.cos(np.radians(params.max_ground_tilt_deg))
    return _tiled_ransac(pts, tile_id.astype(np.int64), n_tiles, draws,
                         params.ransac_distance_m, min_nz, params.min_tile_points)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _tiled_ransac(pts, tile_id, n_tiles, draws, dist, min_nz, min_points):
    n = pts.shape[0]
    count = np.zeros(n_tiles + 1, np.int64)
    for i in range(n):
        count[tile_id[i] + 1] += 1
    start = np.cumsum(count)
    order = np.empty(n, np.int64)
    fill = start[:-1].copy()
    for i in range(n):
        t = tile_id[i]
        order[fill[t]] = i
        fill[t] += 1
    keep = np.ones(n, np.bool_)
    for t in range(n_tiles):
        a = start[t]
        m = start[t + 1] - a
        if m < min_points:
            continue
        best_inliers = -1
        bn = np.zeros(3)
        bd = 0.0
        for k in range(draws.shape[1]):
            p0 = pts[order[a + min(int(draws[t, k, 0] * m), m - 1)]]
            p1 = pts[order[a + min(int(draws[t, k, 1] * m), m - 1)]]
            p2 = pts[order[a + min(int(draws[t, k, 2] * m), m - 1)]]
            ux, uy, uz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
            vx, vy, vz = p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            norm = np.sqrt(nx * nx + ny * ny + nz * nz)
            if norm < 1e-12:
                continue
            nx, ny, nz = nx / norm, ny / norm, nz / norm
            if abs(nz) < min_nz:  # too steep to be ground
                continue
            d0 = nx * p0[0] + ny * p0[1] + nz * p0[2]
            inliers = 0
            for q in range(m):
                p = pts[order[a + q]]
                if abs(nx * p[0] + ny * p[1] + nz * p[2] - d0) <= dist:
                    inliers += 1
            if inliers > best_inliers:
                best_inliers = inliers
                bn[0], bn[1], bn[2] = nx, ny, nz
                bd = d0
        if best_inliers < 0:
            continue  # no admissible plane: nothing to judge by
        for q in range(m):
            i = order[a + q]
            p = pts[i]
            keep[i] = abs(bn[0] * p[0] + bn[1] * p[1] + bn[2] * p[2] - bd) <= dist
    return keep


def voxel_downsample(
    points: np.ndarray, voxel_size: float, labels: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Keep, per voxel of side ``voxel_size`` (m), the point nearest the voxel centroid.

    Returns the kept points (M, 3) and their labels (M,) (or None), in voxel order.
    """
    pts, lab = check_cloud(points, labels)
    size = positive("voxel_size", voxel_size)
    if pts.shape[0] == 0:
        return pts, lab
    key = np.floor((pts - pts.min(axis=0)) / size).astype(np.int64)
    dims = key.max(axis=0) + 1
    flat = (key[:, 2] * dims[1] + key[:, 1]) * dims[0] + key[:, 0]
    order = np.argsort(flat, kind="stable")
    keep = _nearest_to_centroid(pts, flat, order)
    return pts[keep], (None if lab is None else lab[keep])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _nearest_to_centroid(pts, key, order):
    n = order.shape[0]
    out = np.empty(n, np.int64)
    n_out = 0
    a = 0
    while a < n:
        b = a
        while b < n and key[order[b]] == key[order[a]]:
            b += 1
        cx = cy = cz = 0.0
        for q in range(a, b):
            p = pts[order[q]]
            cx += p[0]
            cy += p[1]
            cz += p[2]
        inv = 1.0 / (b - a)
        cx *= inv
        cy *= inv
        cz *= inv
        best = order[a]
        best_d = np.inf
        for q in range(a, b):
            p = pts[order[q]]
            d = (p[0] - cx) ** 2 + (p[1] - cy) ** 2 + (p[2] - cz) ** 2
            if d < best_d:
                best_d = d
                best = order[q]
        out[n_out] = best
        n_out += 1
        a = b
    return out[:n_out]


def project_to_grid(
    points: np.ndarray,
    grid: GridMap,
    labels: np.ndarray | None = None,
) -> GridMap:
    """Write the section 3.2 projection of a cloud into ``grid``'s layers.

    Sets ``elevation`` (m, NaN where no point fell), ``label`` (class id as float,
    ``UNKNOWN_LABEL`` where unlabelled or empty) and ``count`` (points per cell).
    Points outside the grid are ignored. Returns ``grid``.
    """
    pts, lab = check_cloud(points, labels)
    rc = grid.world_to_cell(pts[:, :2])
    inside = grid.contains(pts[:, :2])
    rows, cols = grid.shape
    cell = (rc[:, 0] * cols + rc[:, 1])[inside]
    z = pts[inside, 2]
    lab_in = (np.full(z.shape, UNKNOWN_LABEL, np.uint8) if lab is None
              else lab[inside])
    elev, label, count = project_median_rank(cell, z, lab_in, rows * cols)
    grid[ELEVATION] = elev.reshape(rows, cols)
    grid[LABEL] = label.reshape(rows, cols)
    grid[COUNT] = count.reshape(rows, cols)
    return grid


@nb.njit(cache=True, nogil=True, error_model="numpy")
def project_median_rank(cell, z, lab, n_cells):
    """Section 3.2 per cell: (elevation, label, count) arrays of length ``n_cells`` from
    points with flat cell ids ``cell`` (int64), heights ``z`` and labels ``lab``: a
    counting sort by cell, then the point of rank n // 2 by height (NaN / 255 if empty)."""
    n = cell.shape[0]
    count = np.zeros(n_cells, np.int32)
    for i in range(n):
        count[cell[i]] += 1
    start = np.empty(n_cells + 1, np.int64)
    start[0] = 0
    for c in range(n_cells):
        start[c + 1] = start[c] + count[c]
    fill = start[:-1].copy()
    bucket_z = np.empty(n, np.float64)
    bucket_l = np.empty(n, np.uint8)
    for i in range(n):
        k = fill[cell[i]]
        bucket_z[k] = z[i]
        bucket_l[k] = lab[i]
        fill[cell[i]] += 1
    elev = np.full(n_cells, np.nan, np.float32)
    label = np.full(n_cells, np.float32(UNKNOWN_LABEL), np.float32)
    for c in range(n_cells):
        m = count[c]
        if m == 0:
            continue
        a = start[c]
        if m <= 16:  # insertion sort of the cell's few points by height
            for q in range(a + 1, a + m):
                vz = bucket_z[q]
                vl = bucket_l[q]
                r = q - 1
                while r >= a and bucket_z[r] > vz:
                    bucket_z[r + 1] = bucket_z[r]
                    bucket_l[r + 1] = bucket_l[r]
                    r -= 1
                bucket_z[r + 1] = vz
                bucket_l[r + 1] = vl
        else:  # many points in one cell: an O(m log m) sort
            idx = np.argsort(bucket_z[a:a + m], kind="mergesort")
            bucket_z[a:a + m] = bucket_z[a:a + m][idx]
            bucket_l[a:a + m] = bucket_l[a:a + m][idx]
        k = a + m // 2
        elev[c] = bucket_z[k]
        label[c] = bucket_l[k]
    return elev, label, count.astype(np.float32)
