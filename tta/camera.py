"""A calibrated, rectified stereo pair: pinhole intrinsics, baseline and mounting.

Frames (all right-handed, metres): the **optical frame** of a camera (OpenCV's: x right,
y down, z along the optical axis), the **rover frame** (x forward, y left, z up) and the
world frame. Both cameras share one orientation and the right one sits at +baseline on
the left one's optical x axis, so images are already rectified. Poses are (4, 4)
homogeneous transforms named ``a_from_b``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


def make_pose(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a 3-vector."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def invert_pose(pose: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transform."""
    r = pose[:3, :3]
    return make_pose(r.T, -r.T @ pose[:3, 3])


@dataclass(frozen=True, eq=False)
class StereoRig:
    """A rectified stereo pair: intrinsics, baseline, Q and the camera mounting.

    Attributes
    ----------
    width, height : image size in pixels.
    K : (3, 3) intrinsic matrix of both cameras (pixels).
    baseline_m : distance between the optical centres, the right camera at +x.
    rover_from_left : (4, 4) pose of the left optical frame in the rover frame.
    """

    width: int
    height: int
    K: np.ndarray
    baseline_m: float
    rover_from_left: np.ndarray

    # ---- intrinsics -------------------------------------------------------------------
    @property
    def focal_px(self) -> float:
        """Focal length in pixels (both axes)."""
        return float(self.K[0, 0])

    @property
    def Q(self) -> np.ndarray:  # noqa: N802 (OpenCV's name for it)
        """(4, 4) disparity-to-depth matrix: ``Q @ (u, v, d, 1)`` = (X, Y, Z, W) in the left
        optical frame, point = XYZ / W (OpenCV's ``stereoRectify`` form, equal principal
        points)."""
        f, cx, cy = self.K[0, 0], self.K[0, 2], self.K[1, 2]
        return np.array([[1.0, 0.0, 0.0, -cx], [0.0, 1.0, 0.0, -cy], [0.0, 0.0, 0.0, f],
                         [0.0, 0.0, 1.0 / self.baseline_m, 0.0]])

    def downsampled(self, factor: int) -> StereoRig:
        """The rig seen through ``factor`` x ``factor`` pixel-block averaging.

        A coarse pixel ``u`` covers fine pixels ``factor u .. factor u + factor - 1``,
        so fine ``x = factor x' + (factor - 1) / 2``.
        """
        if isinstance(factor, bool) or int(factor) != factor or factor < 1:
            raise ValueError(f"factor must be an integer >= 1, got {factor!r}")
        if self.width % factor or self.height % factor:
            raise ValueError(f"image size {self.width} x {self.height} is not a multiple of "
                             f"the downsampling factor {factor}")
        k = self.K.copy()
        k[0, 0] /= factor
        k[1, 1] /= factor
        k[:2, 2] = (k[:2, 2] - (factor - 1) / 2.0) / factor
        return replace(self, width=self.width // factor, height=self.height // factor, K=k)

    def project(self, points_optical: np.ndarray) -> np.ndarray:
        """Pixel (u, v) of (N, 3) points in the left optical frame (z > 0); returns (N, 2)."""
        p = np.asarray(points_optical, dtype=np.float64)
        uvw = p @ self.K.T
        return uvw[:, :2] / uvw[:, 2:3]

    def rays(self) -> np.ndarray:
        """(H, W, 3) left optical-frame directions with z = 1 through every pixel centre."""
        v, u = np.mgrid[0:self.height, 0:self.width].astype(np.float64)
        f, cx, cy = self.K[0, 0], self.K[0, 2], self.K[1, 2]
        return np.stack([(u - cx) / f, (v - cy) / f, np.ones_like(u)], axis=-1)
