"""Expected traverse time of a path (the "Time" column of the paper's Table 4).

The paper does not state its model; this one is explicit. Over a piece of path of
length ``ds`` on a cell of cost ``c`` with curvature ``k`` the rover drives at

    v = v_max * (1 - cost_slowdown * c) * (1 - steer_slowdown * min(|k| R_mr, 1))

and a heading change sharper than the turning circle allows (the corners of an A* path)
is made as a point turn at ``point_turn_rate_rad_s``. R_mr is the ``rover``'s; the speeds
are of a Mars rover's order (Zhurong and Curiosity drive at a few cm/s), slower than the
simulated rover's top speed (:attr:`RoverSpec.max_speed_mps`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.core.validation import positive, unit_interval

from .metrics import resample, sample_cost


@dataclass(frozen=True)
class SpeedModel:
    """Speeds of the traverse-time model; see the module docstring."""

    rover: RoverSpec = field(default_factory=RoverSpec)
    max_speed_m_s: float = 0.04
    cost_slowdown: float = 0.7
    steer_slowdown: float = 0.3
    point_turn_rate_rad_s: float = 0.05

    def __post_init__(self) -> None:
        positive("max_speed_m_s", self.max_speed_m_s)
        if unit_interval("cost_slowdown", self.cost_slowdown) >= 1.0:
            raise ValueError("cost_slowdown must be < 1 (the rover must move on cost < 1)")
        if unit_interval("steer_slowdown", self.steer_slowdown) >= 1.0:
            raise ValueError("steer_slowdown must be < 1")
        positive("point_turn_rate_rad_s", self.point_turn_rate_rad_s)


def traverse_time(poses: np.ndarray, cost: np.ndarray, resolution: float,
                  origin: tuple[float, float] = (0.0, 0.0),
                  model: SpeedModel | None = None) -> float:
    """Expected time, seconds, to drive the (N, 3) poses over ``cost`` (rows, cols)."""
    model = model or SpeedModel()
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] < 2:
        raise ValueError(f"poses must have shape (N, 2) or (N, 3), got {poses.shape}")
    if poses.shape[0] < 2:
        return 0.0
    d = np.diff(poses[:, :2], axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    keep = ds > 1e-9
    d, ds = d[keep], ds[keep]
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading))))
    # heading change at each interior vertex, shared by its two segments
    arc = 0.5 * (ds[:-1] + ds[1:])
    drivable = arc / model.rover.min_turn_radius_m
    curvature = np.zeros_like(ds)
    k_vertex = np.minimum(turn, drivable) / np.maximum(arc, 1e-12)
    curvature[:-1] = np.maximum(curvature[:-1], k_vertex)
    curvature[1:] = np.maximum(curvature[1:], k_vertex)
    point_turn = np.maximum(turn - drivable, 0.0).sum()
    xy = np.concatenate([poses[:1, :2], poses[1:, :2][keep]])
    mid, piece, seg = resample(xy, resolution / 2)
    c = sample_cost(cost, mid, resolution, origin)
    v = (model.max_speed_m_s * (1.0 - model.cost_slowdown * np.clip(c, 0.0, 1.0))
         * (1.0 - model.steer_slowdown
            * np.minimum(curvature[seg] * model.rover.min_turn_radius_m, 1.0)))
    return float((piece / v).sum() + point_turn / model.point_turn_rate_rad_s)
