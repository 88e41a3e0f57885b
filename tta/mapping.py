"""A point cloud to a filled 2.5D grid map: the paper's section 3.1-3.2 pipeline in one call."""

from __future__ import annotations

import numpy as np

from marstta.core.grid import ELEVATION, LABEL, GridMap

from .idw import IDWParams, idw_fill
from .pointcloud import (
    CloudFilterParams,
    check_cloud,
    project_to_grid,
    ransac_ground_filter,
    voxel_downsample,
)


def cloud_to_grid_map(
    points: np.ndarray,
    grid: GridMap,
    rng: np.random.Generator,
    labels: np.ndarray | None = None,
    cloud_params: CloudFilterParams | None = None,
    idw_params: IDWParams | None = None,
) -> GridMap:
    """RANSAC filter, voxel downsampling, section 3.2 projection and IDW fill into ``grid``.

    ``points`` (N, 3) world metres; ``labels`` (N,) class ids or None. Writes the
    ``elevation``, ``label`` and ``count`` layers of ``grid`` (count is the number
    of points after filtering, 0 in filled cells) and returns it.
    """
    cloud_params = CloudFilterParams() if cloud_params is None else cloud_params
    pts, lab = check_cloud(points, labels)
    keep = ransac_ground_filter(pts, rng, cloud_params)
    pts, lab = voxel_downsample(pts[keep], cloud_params.voxel_size_m,
                                None if lab is None else lab[keep])
    project_to_grid(pts, grid, lab)
    label_int = grid[LABEL]
    filled, label_filled = idw_fill(grid[ELEVATION], grid.resolution, idw_params, label_int)
    grid[ELEVATION] = filled
    grid[LABEL] = label_filled
    return grid
