"""Independent checks of a planned path: none of them reuses the planner's code."""

from __future__ import annotations

import numpy as np


def wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def curvature_from_positions(xy: np.ndarray) -> np.ndarray:
    """Curvature of the circle through each three consecutive points, 1/m."""
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                  np.linalg.norm(a - c, axis=1))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    return 2 * np.abs(cross) / np.maximum(ab * bc * ca, 1e-15)


def footprint_cells(pose: np.ndarray, length: float, width: float, resolution: float,
                    origin=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of every cell whose centre lies inside the rectangle at pose."""
    x, y, yaw = pose
    reach = np.hypot(length, width) / 2 + resolution
    c0 = int(np.floor((x - reach - origin[0]) / resolution))
    r0 = int(np.floor((y - reach - origin[1]) / resolution))
    n = int(np.ceil(2 * reach / resolution)) + 2
    rr, cc = np.mgrid[r0:r0 + n, c0:c0 + n]
    px = origin[0] + (cc + 0.5) * resolution - x
    py = origin[1] + (rr + 0.5) * resolution - y
    along = px * np.cos(yaw) + py * np.sin(yaw)
    across = -px * np.sin(yaw) + py * np.cos(yaw)
    inside = (np.abs(along) <= length / 2) & (np.abs(across) <= width / 2)
    return rr[inside], cc[inside]


def check_hybrid_path(poses, start, goal, cost, resolution, params, origin=(0.0, 0.0)):
    """Assert every property an "ok" hybrid A* path must have."""
    poses = np.asarray(poses)
    assert poses.ndim == 2 and poses.shape[1] == 3 and poses.shape[0] >= 1
    assert np.isfinite(poses).all()
    # starts at the start pose
    np.testing.assert_allclose(poses[0, :2], start[:2], atol=1e-9)
    assert abs(wrap(poses[0, 2] - start[2])) < 1e-9
    # ends within tolerance of the goal
    assert np.hypot(*(poses[-1, :2] - np.asarray(goal[:2]))) <= params.goal_tolerance_m + 1e-9
    if len(goal) == 3:
        assert abs(wrap(poses[-1, 2] - goal[2])) <= np.radians(params.goal_tolerance_yaw_deg) \
            + 1e-9
    if poses.shape[0] == 1:  # the start is already within the goal tolerance
        return
    # continuous: no jumps in position or heading
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    assert step.max() <= params.collision_step_m + 1e-6, step.max()
    assert step.min() > 0.0
    dyaw = np.abs(wrap(np.diff(poses[:, 2])))
    assert (dyaw <= step / params.min_turn_radius_m * (1 + 1e-3)).all(), (dyaw / step).max()
    # forward motion: the chord of each piece points along the mean heading (exactly on
    # one arc; within kappa * ds / 4 where a piece straddles two segments)
    chord = np.arctan2(*np.diff(poses[:, :2], axis=0).T[::-1])
    mean_yaw = poses[:-1, 2] + 0.5 * wrap(np.diff(poses[:, 2]))
    tol = params.collision_step_m / params.min_turn_radius_m / 4 + 1e-6
    assert (np.abs(wrap(chord - mean_yaw)) < tol).all(), np.abs(wrap(chord - mean_yaw)).max()
    # curvature measured from the positions alone
    kappa = curvature_from_positions(poses[:, :2])
    assert (kappa <= (1 + 1e-3) / params.min_turn_radius_m).all(), kappa.max()
    # footprint clear of impassable cells and inside the map
    length = params.rover.length_m + 2 * params.footprint_padding_m
    width = params.rover.width_m + 2 * params.footprint_padding_m
    for pose in poses:
        rr, cc = footprint_cells(pose, length, width, resolution, origin)
        assert rr.min() >= 0 and cc.min() >= 0
        assert rr.max() < cost.shape[0] and cc.max() < cost.shape[1]
        assert (cost[rr, cc] < 1.0).all(), pose
