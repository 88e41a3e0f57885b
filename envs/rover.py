"""The MuJoCo rover: its MJCF, the check against its :class:`RoverSpec`, wheel commands.

The model is ``assets/rover/rover.xml``: a six-wheel rocker-bogie rover (MER-like,
scaled to the paper's L) with four steerable corner wheels; its dimensions are a
:class:`~marstta.core.rover.RoverSpec`, checked against the compiled model here. A
(speed, curvature) command becomes per-wheel steering angles and spin rates (Ackermann
geometry about an instantaneous centre of rotation on the middle axle, so no wheel
scrubs).
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from marstta.assets import asset_path
from marstta.core.rover import RoverSpec

#: The rover's MJCF file.
ROVER_XML: Path = asset_path("rover", "rover.xml")

#: Wheel order used by every per-wheel array: front, middle, rear; left then right.
WHEELS: tuple[str, ...] = ("fl", "ml", "rl", "fr", "mr", "rr")
#: The steerable wheels, in the order of the steering actuators.
STEERED: tuple[str, ...] = ("fl", "rl", "fr", "rr")

#: Mars surface gravity, m/s^2.
MARS_GRAVITY = 3.721




@cache
def _wheel_layout(rover: RoverSpec) -> tuple[np.ndarray, list[int]]:
    """The rover's wheel (x, y) in the chassis frame (``WHEELS`` order; read-only) and
    the indices of the steered wheels, computed once per rover."""
    xy = rover.wheel_xy()
    xy.setflags(write=False)
    return xy, [WHEELS.index(w) for w in STEERED]


def wheel_commands(speed: float, curvature: float, rover: RoverSpec
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Steering angles and ground speeds of the wheels for a body speed and path curvature.

    Parameters
    ----------
    speed : forward speed of the chassis centre, m/s (negative reverses).
    curvature : path curvature of the chassis centre, 1/m (positive turns left).

    Returns
    -------
    steer : (4,) steering angles of ``STEERED`` wheels, radians.
    wheel_speed : (6,) ground speeds of the ``WHEELS`` (m/s), each proportional to its
        distance from the centre of rotation, so that no wheel scrubs.
    """
    xy, steered = _wheel_layout(rover)
    if abs(curvature) < 1e-9:
        return np.zeros(len(steered)), np.full(len(xy), float(speed))
    radius = 1.0 / curvature  # centre of rotation at (0, radius) in the chassis frame
    dy = radius - xy[:, 1]
    angle = np.arctan2(xy[:, 0], dy)
    angle = np.where(dy < 0.0, angle - math.pi * np.sign(angle), angle)  # right-hand turns
    dist = np.hypot(xy[:, 0], dy)
    wheel_speed = speed * dist / abs(radius)
    return angle[steered], wheel_speed


def check_model(model: mujoco.MjModel, rover: RoverSpec) -> None:
    """Raise ``ValueError`` if the compiled model disagrees with ``rover``.

    Checks the wheel radius, the wheel positions relative to the chassis on flat
    ground (to 1 mm) and the Navcam baseline.
    """
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chassis = model.body("chassis").id
    origin = data.xpos[chassis]
    for i, w in enumerate(WHEELS):
        g = model.geom(f"wheel_{w}")
        if not math.isclose(g.size[0], rover.wheel_radius_m, abs_tol=1e-9):
            raise ValueError(f"wheel_{w} radius {g.size[0]} differs from {rover.wheel_radius_m}")
        rel = data.geom_xpos[g.id] - origin
        expect = np.r_[rover.wheel_xy()[i], rover.wheel_radius_m - rover.ride_height_m]
        if not np.allclose(rel, expect, atol=1e-3):
            raise ValueError(f"wheel_{w} sits at {rel.round(4)} in the chassis frame, "
                             f"the spec says {expect}")
    left = data.cam_xpos[model.camera("navcam_left").id]
    right = data.cam_xpos[model.camera("navcam_right").id]
    if not math.isclose(float(np.linalg.norm(left - right)), rover.navcam_baseline_m,
                        abs_tol=1e-6):
        raise ValueError("navcam baseline differs from the rover spec")
    height = left[2] - origin[2] + rover.ride_height_m
    if not math.isclose(float(height), rover.navcam_height_m, abs_tol=1e-3):
        raise ValueError(f"navcam height {height:.4f} m differs from {rover.navcam_height_m}")
