"""Stereo matching of the rectified Navcam pair and reprojection to a point cloud.

OpenCV's semi-global block matcher (``cv2.StereoSGBM``) runs on the grey images,
optionally after ``downsample`` x ``downsample`` block averaging (the MER rovers also
matched reduced Navcam images on board; it divides the matching cost by
``downsample**3``: a 1024 px pair at full resolution takes about 0.5 s on one core
here, at 2 x 2 about 0.08 s). Its output is fixed point with 4 fractional bits (``/ 16``);
pixels are invalid where OpenCV marks them (below ``min_disparity``: the uniqueness
check, the left-right check and the speckle filter write that value), where the
image has too little texture to match (RMS horizontal grey-level gradient below
``min_texture`` levels per pixel), where the match would fall outside the right
image (the left border: ``u < d``), and where the depth is outside
``[min_range_m, max_range_m]``. The images are padded on the left by the disparity
range before matching, so the left border costs only the pixels whose match truly is
outside the right image (of those, the few random matches that pass the checks are
mostly at tiny disparities, beyond ``max_range_m``).

Valid pixels are reprojected with the rig's Q matrix (in closed form) into the left
optical frame, then into the world by the rover pose, optionally perturbed to mimic
odometry drift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from marstta.core.validation import non_negative, positive

from .camera import StereoRig, make_pose


@dataclass(frozen=True)
class StereoParams:
    """SGBM and masking settings.

    ``num_disparities`` 144 (at the matching resolution, a multiple of 16) reaches
    1.8 m at 1024 px downsampled twice, nearer than the flat ground at the bottom
    of the Navcam image (2.1 m). ``block_size`` 5 px; ``P1``, ``P2`` are
    ``p1_factor``, ``p2_factor`` times ``block_size**2`` (OpenCV's suggestion for
    one channel). ``uniqueness_ratio`` percent margin of the best cost over the
    second; ``speckle_window_size`` px and ``speckle_range`` (disparity px) of the
    speckle filter; ``disp12_max_diff`` px of the left-right check (15 and 200 px
    reject most random matches of pixels whose true match is out of range).
    ``min_texture`` grey levels per pixel of RMS horizontal gradient over
    ``texture_window`` px squares.
    """

    downsample: int = 2
    min_disparity: int = 0
    num_disparities: int = 144
    block_size: int = 5
    p1_factor: int = 8
    p2_factor: int = 32
    uniqueness_ratio: int = 15
    speckle_window_size: int = 200
    speckle_range: int = 2
    disp12_max_diff: int = 1
    min_texture: float = 1.0
    texture_window: int = 7
    min_range_m: float = 0.5
    max_range_m: float = 12.0
    three_way: bool = True

    def __post_init__(self) -> None:
        ints = {"downsample": 1, "min_disparity": 0, "num_disparities": 16, "block_size": 1,
                "p1_factor": 0, "p2_factor": 0, "uniqueness_ratio": 0,
                "speckle_window_size": 0, "speckle_range": 0, "disp12_max_diff": 0,
                "texture_window": 1}
        for name, low in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        if self.num_disparities % 16:
            raise ValueError(f"num_disparities must be a multiple of 16, got "
                             f"{self.num_disparities}")
        if self.block_size % 2 == 0:
            raise ValueError(f"block_size must be odd, got {self.block_size}")
        if self.p2_factor <= self.p1_factor:
            raise ValueError("p2_factor must exceed p1_factor (OpenCV needs P2 > P1)")
        non_negative("min_texture", self.min_texture)
        positive("min_range_m", self.min_range_m)
        if positive("max_range_m", self.max_range_m) <= self.min_range_m:
            raise ValueError("max_range_m must exceed min_range_m")


@dataclass(frozen=True, eq=False)
class StereoCloud:
    """The result of matching one pair.

    ``disparity`` float32 (h, w) at the matching resolution (pixels there, NaN where
    invalid); ``rig`` the rig at that resolution; ``points`` (N, 3) float64 valid points
    in the left optical frame (m); ``pixels`` (N, 2) int64 (row, col) of each point at
    the matching resolution; ``downsample`` the factor to the full images.
    """

    disparity: np.ndarray
    rig: StereoRig
    points: np.ndarray
    pixels: np.ndarray
    downsample: int

    def sample(self, image: np.ndarray) -> np.ndarray:
        """Values of a full-resolution per-pixel ``image`` (H, W, ...) at the points' pixels
        (the centre pixel of each averaged block); returns (N, ...)."""
        f = self.downsample
        img = np.asarray(image)
        expect = (self.rig.height * f, self.rig.width * f)
        if img.shape[:2] != expect:
            raise ValueError(f"image must be {expect[0]} x {expect[1]}, got {img.shape[:2]}")
        return img[self.pixels[:, 0] * f + f // 2, self.pixels[:, 1] * f + f // 2]


def _grey(image: np.ndarray, name: str, factor: int) -> np.ndarray:
    img = np.asarray(image)
    if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] != 3):
        raise ValueError(f"{name} must be a uint8 (H, W) or (H, W, 3) image, "
                         f"got {img.dtype} {img.shape}")
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY) if img.ndim == 3 else img
    if factor > 1:
        h, w = grey.shape
        grey = cv2.resize(grey, (w // factor, h // factor), interpolation=cv2.INTER_AREA)
    return grey


def _matcher(p: StereoParams) -> cv2.StereoSGBM:
    area = p.block_size * p.block_size
    mode = cv2.STEREO_SGBM_MODE_SGBM_3WAY if p.three_way else cv2.STEREO_SGBM_MODE_SGBM
    return cv2.StereoSGBM_create(
        minDisparity=p.min_disparity, numDisparities=p.num_disparities,
        blockSize=p.block_size, P1=p.p1_factor * area, P2=p.p2_factor * area,
        disp12MaxDiff=p.disp12_max_diff, uniquenessRatio=p.uniqueness_ratio,
        speckleWindowSize=p.speckle_window_size, speckleRange=p.speckle_range, mode=mode)


def compute_disparity(left: np.ndarray, right: np.ndarray,
                      params: StereoParams | None = None) -> np.ndarray:
    """Disparity (pixels of the matching resolution, NaN invalid) of a rectified pair.

    ``left``, ``right`` uint8 (H, W, 3) RGB or (H, W) grey, H and W multiples of
    ``params.downsample``; returns float32 (H / downsample, W / downsample).
    """
    p = StereoParams() if params is None else params
    f = p.downsample
    a, b = np.asarray(left), np.asarray(right)
    if a.shape != b.shape:
        raise ValueError(f"left {a.shape} and right {b.shape} images differ in shape")
    if a.ndim >= 2 and (a.shape[0] % f or a.shape[1] % f):
        raise ValueError(f"image size {a.shape[:2]} is not a multiple of downsample {f}")
    gl, gr = _grey(a, "left", f), _grey(b, "right", f)
    pad = p.min_disparity + p.num_disparities
    raw = _matcher(p).compute(cv2.copyMakeBorder(gl, 0, 0, pad, 0, cv2.BORDER_CONSTANT, value=0),
                              cv2.copyMakeBorder(gr, 0, 0, pad, 0, cv2.BORDER_CONSTANT, value=0))
    raw = raw[:, pad:]
    disp = raw.astype(np.float32) / 16.0
    cols = np.arange(disp.shape[1], dtype=np.float32)[None, :]
    invalid = (raw < p.min_disparity * 16) | (disp > cols)  # rejected, or off the right image
    invalid |= _texture(gl, p.texture_window) < p.min_texture
    disp[invalid] = np.nan
    return disp


def _texture(grey: np.ndarray, window: int) -> np.ndarray:
    """RMS horizontal grey-level gradient (levels per pixel) over ``window`` squares:
    what matching along the rows has to go on (a vertical sky gradient has none)."""
    gx = cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3, scale=0.125, borderType=cv2.BORDER_REFLECT)
    energy = cv2.boxFilter(gx * gx, -1, (window, window), borderType=cv2.BORDER_REFLECT)
    return np.sqrt(np.maximum(energy, 0.0))


def reproject(disparity: np.ndarray, rig: StereoRig,
              params: StereoParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Left optical-frame points (N, 3) and their (row, col) pixels (N, 2) of the valid
    pixels of ``disparity`` (at ``rig``'s resolution), within the range limits."""
    p = StereoParams() if params is None else params
    d = np.asarray(disparity)
    if d.shape != (rig.height, rig.width):
        raise ValueError(f"disparity must be {rig.height} x {rig.width} (the rig's size), "
                         f"got {d.shape}")
    pix = np.argwhere(np.isfinite(d) & (d > 0))
    # Q @ (u, v, d, 1) = (u - cx, v - cy, f, d / B): the point is (u - cx, v - cy, f) B / d
    f, cx, cy = rig.K[0, 0], rig.K[0, 2], rig.K[1, 2]
    scale = rig.baseline_m / d[pix[:, 0], pix[:, 1]].astype(np.float64)
    pts = np.empty((len(pix), 3))
    pts[:, 0] = (pix[:, 1] - cx) * scale
    pts[:, 1] = (pix[:, 0] - cy) * scale
    pts[:, 2] = f * scale
    keep = (pts[:, 2] >= p.min_range_m) & (pts[:, 2] <= p.max_range_m)
    return pts[keep], pix[keep]


def match(left: np.ndarray, right: np.ndarray, rig: StereoRig,
          params: StereoParams | None = None) -> StereoCloud:
    """Match a full-resolution pair of ``rig`` and reproject it (left optical frame)."""
    p = StereoParams() if params is None else params
    if np.shape(left)[:2] != (rig.height, rig.width):
        raise ValueError(f"images must be {rig.height} x {rig.width} (the rig's size), "
                         f"got {np.shape(left)[:2]}")
    coarse = rig.downsampled(p.downsample)
    disp = compute_disparity(left, right, p)
    pts, pix = reproject(disp, coarse, p)
    return StereoCloud(disparity=disp, rig=coarse, points=pts, pixels=pix, downsample=p.downsample)


@dataclass(frozen=True)
class PoseNoise:
    """Odometry-like pose error: Gaussian translation (m, per axis) and rotation (degrees,
    about a uniformly random axis)."""

    translation_m: float = 0.0
    rotation_deg: float = 0.0

    def __post_init__(self) -> None:
        non_negative("translation_m", self.translation_m)
        non_negative("rotation_deg", self.rotation_deg)


def perturb_pose(pose: np.ndarray, noise: PoseNoise, rng: np.random.Generator) -> np.ndarray:
    """``pose`` (4, 4) composed with a random rigid error drawn from ``rng``."""
    axis = rng.standard_normal(3)
    axis /= max(float(np.linalg.norm(axis)), 1e-12)
    angle = math.radians(noise.rotation_deg) * float(rng.standard_normal())
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    rot = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)  # Rodrigues
    err = make_pose(rot, noise.translation_m * rng.standard_normal(3))
    return np.asarray(pose, dtype=np.float64) @ err


def to_world(points: np.ndarray, world_from_frame: np.ndarray) -> np.ndarray:
    """(N, 3) points of a frame mapped into the world by the (4, 4) pose of that frame."""
    pts = np.asarray(points, dtype=np.float64)
    t = np.asarray(world_from_frame, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {pts.shape}")
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise ValueError(f"world_from_frame must be a finite (4, 4) transform, got {t.shape}")
    return pts @ t[:3, :3].T + t[:3, 3]
