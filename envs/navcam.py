"""The Navcam stereo pair: a calibrated, rectified pinhole rig, and its rendering.

Frames (all right-handed, metres):

* **optical frame** of a camera (OpenCV's): x right, y down, z along the optical axis.
  MuJoCo's camera frame is x right, y up, looking along -z, so the optical frame is
  MuJoCo's with y and z negated.
* **rover frame**: the ``chassis`` body frame (x forward, y left, z up).
* **world frame**: MuJoCo's.

Intrinsics follow from MuJoCo's vertical field of view ``fovy`` and the image size:
``f = (H / 2) / tan(fovy / 2)`` pixels for both axes (square pixels) and the principal
point at the image centre, ``cx = (W - 1) / 2``, ``cy = (H - 1) / 2`` with pixel
centres at integer coordinates. The two cameras share one orientation and are
displaced along the optical x axis (the right camera at +baseline), so the rendered
pair is already rectified; :func:`rig_from_model` checks this and returns the
:class:`~marstta.tta.camera.StereoRig` the matcher works with.

Rendering uses one :class:`mujoco.Renderer` for every frame; RGB is what the stereo
matcher sees. Depth and segmentation of the left camera are rendered only on
request, as ground truth for tests, metrics and labels, never as the sensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from marstta.tta.camera import StereoRig, invert_pose, make_pose

from . import rendering

#: Optical frame axes expressed in MuJoCo's camera frame (y and z negated).
_MJ_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])
#: Tolerance (radians, metres) of the rectification check on the rig's geometry.
_RECTIFIED_TOL = 1e-6


@dataclass(frozen=True)
class NavcamParams:
    """Navcam settings: image size (pixels) and the MJCF names of the rig.

    1024 x 1024 like the real Navcam; 512 x 512 for speed.
    """

    width: int = 1024
    height: int = 1024
    left_camera: str = "navcam_left"
    right_camera: str = "navcam_right"
    rover_body: str = "chassis"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 16:
                raise ValueError(f"{name} must be an integer >= 16 pixels, got {v!r}")


@dataclass(frozen=True)
class NavcamIds:
    """MuJoCo ids of the two Navcams and of the body that carries them."""

    left_camera: int
    right_camera: int
    rover_body: int


def rig_from_model(model: mujoco.MjModel, params: NavcamParams | None = None
                   ) -> tuple[StereoRig, NavcamIds]:
    """The rig of ``model``'s two Navcams at ``params``' resolution, and their ids.

    Raises ``ValueError`` for unknown names, cameras not mounted on the rover body,
    or a pair that is not rectified (different orientation or field of view, or a
    displacement not along the optical x axis).
    """
    p = NavcamParams() if params is None else params
    try:
        left = model.camera(p.left_camera).id
        right = model.camera(p.right_camera).id
        body = model.body(p.rover_body).id
    except KeyError as exc:
        raise ValueError(f"the model lacks a Navcam element: {exc}") from None
    for cam in (left, right):
        if model.cam_bodyid[cam] != body:
            raise ValueError(f"camera {model.camera(cam).name!r} is not mounted on body "
                             f"{p.rover_body!r}")
        if model.cam_mode[cam] != mujoco.mjtCamLight.mjCAMLIGHT_FIXED:
            raise ValueError(f"camera {model.camera(cam).name!r} must be fixed to its body")
    fovy = float(model.cam_fovy[left])
    if not math.isclose(fovy, float(model.cam_fovy[right]), abs_tol=1e-9):
        raise ValueError("the two Navcams have different fields of view")
    poses = []
    for cam in (left, right):
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.cam_quat[cam])
        poses.append(make_pose(rot.reshape(3, 3) @ _MJ_FROM_OPTICAL, model.cam_pos[cam]))
    rover_from_left, rover_from_right = poses
    if not np.allclose(rover_from_left[:3, :3], rover_from_right[:3, :3],
                       atol=_RECTIFIED_TOL):
        raise ValueError("the two Navcams are not parallel: the pair is not rectified")
    offset = invert_pose(rover_from_left) @ rover_from_right  # right in the left frame
    shift = offset[:3, 3]
    baseline = float(shift[0])
    if baseline <= 0.0 or not np.allclose(shift[1:], 0.0, atol=_RECTIFIED_TOL):
        raise ValueError(f"the right Navcam must sit on the left one's +x axis, "
                         f"found an offset of {shift.round(6).tolist()} m")
    f = (p.height / 2.0) / math.tan(math.radians(fovy) / 2.0)
    k = np.array([[f, 0.0, (p.width - 1) / 2.0], [0.0, f, (p.height - 1) / 2.0],
                  [0.0, 0.0, 1.0]])
    rig = StereoRig(width=p.width, height=p.height, K=k, baseline_m=baseline,
                    rover_from_left=rover_from_left)
    return rig, NavcamIds(left_camera=left, right_camera=right, rover_body=body)


@dataclass(frozen=True, eq=False)
class NavcamFrame:
    """One stereo capture.

    ``left``, ``right`` uint8 (H, W, 3); ``depth`` float32 (H, W) optical-axis depth of
    the left camera in metres and ``segmentation`` int32 (H, W, 2) (object id, object
    type) of the left camera, or None when not rendered (ground truth only);
    ``world_from_rover`` (4, 4) the true rover pose at capture.
    """

    left: np.ndarray
    right: np.ndarray
    world_from_rover: np.ndarray
    depth: np.ndarray | None = None
    segmentation: np.ndarray | None = None


class NavcamRenderer:
    """Renders the rig of ``model`` with one reused offscreen :class:`mujoco.Renderer`.

    The model's offscreen buffer (``visual.global.offwidth/offheight``) must be at
    least the image size.
    """

    def __init__(self, model: mujoco.MjModel, params: NavcamParams | None = None) -> None:
        self.params = NavcamParams() if params is None else params
        self.rig, self.ids = rig_from_model(model, self.params)
        self.model = model
        p = self.params
        if p.width > model.vis.global_.offwidth or p.height > model.vis.global_.offheight:
            raise ValueError(
                f"Navcam {p.width} x {p.height} exceeds the model's offscreen buffer "
                f"{model.vis.global_.offwidth} x {model.vis.global_.offheight}; build the "
                f"scene with a larger SceneSettings.offscreen_size")
        rendering.require_offscreen()
        self._renderer = mujoco.Renderer(model, p.height, p.width)

    def _render(self, data: mujoco.MjData, camera: int) -> np.ndarray:
        self._renderer.update_scene(data, camera)
        return self._renderer.render().copy()

    def render(self, data: mujoco.MjData, depth: bool = False,
               segmentation: bool = False) -> NavcamFrame:
        """Render the pair at ``data``'s state (plus left ground-truth depth and
        segmentation on request)."""
        left = self._render(data, self.ids.left_camera)
        right = self._render(data, self.ids.right_camera)
        d = s = None
        if depth:
            self._renderer.enable_depth_rendering()
            try:
                d = self._render(data, self.ids.left_camera).astype(np.float32, copy=False)
            finally:
                self._renderer.disable_depth_rendering()
        if segmentation:
            self._renderer.enable_segmentation_rendering()
            try:
                s = self._render(data, self.ids.left_camera).astype(np.int32, copy=False)
            finally:
                self._renderer.disable_segmentation_rendering()
        return NavcamFrame(left=left, right=right, world_from_rover=self.world_from_rover(data),
                           depth=d, segmentation=s)

    def world_from_rover(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 4) pose of the rover frame in the world at ``data``'s state."""
        b = self.ids.rover_body
        return make_pose(data.xmat[b].reshape(3, 3), data.xpos[b])

    def close(self) -> None:
        """Release the GL context."""
        self._renderer.close()

    def __enter__(self) -> NavcamRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def set_rover_pose(model: mujoco.MjModel, data: mujoco.MjData, position: np.ndarray,
                   yaw: float, pitch: float = 0.0, roll: float = 0.0,
                   body: str = "chassis") -> None:
    """Put the rover's free-floating ``body`` at ``position`` (x, y, z, m) with the given
    yaw, pitch (nose down positive, as MuJoCo's y axis turns) and roll (radians), and run
    ``mj_forward``: a kinematic placement for capturing frames, no physics."""
    pos = np.asarray(position, dtype=np.float64)
    if pos.shape != (3,) or not np.isfinite(pos).all():
        raise ValueError(f"position must be finite (x, y, z), got {position!r}")
    b = model.body(body).id
    jnt = model.body_jntadr[b]
    if model.body_jntnum[b] < 1 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"body {body!r} has no free joint")
    quat = np.empty(4)
    mujoco.mju_euler2Quat(quat, np.array([roll, pitch, yaw], dtype=np.float64), "XYZ")
    adr = model.jnt_qposadr[jnt]
    data.qpos[adr:adr + 3] = pos
    data.qpos[adr + 3:adr + 7] = quat
    mujoco.mj_forward(model, data)
