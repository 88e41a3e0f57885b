"""Stereo matching and reprojection: synthetic pairs with known disparity, rendered scenes
with known geometry (flat ground, a block, a 90 degree turn), empty frames."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from navcam_scenes import NAVCAM, YAW_90, blocks, compile_scene, flat, place

from marstta.envs.navcam import NavcamRenderer
from marstta.tta import FusionParams, MapFusion
from marstta.tta.stereo import (
    PoseNoise,
    StereoParams,
    compute_disparity,
    match,
    perturb_pose,
    reproject,
    to_world,
)

NO_DOWNSAMPLE = StereoParams(downsample=1, num_disparities=64)
#: full-resolution matching of the small test renders (192 px: ground from 2.1 m at 46 px)
RENDERED = NO_DOWNSAMPLE


def textured(shape: tuple[int, int], seed: int = 0) -> np.ndarray:
    """A random texture with some spatial correlation (uint8 grey)."""
    rng = np.random.default_rng(seed)
    img = rng.random(shape).astype(np.float32) * 255.0
    return np.clip(cv2.GaussianBlur(img, (5, 5), 1.0), 0, 255).astype(np.uint8)


def shifted(img: np.ndarray, disparity: float) -> np.ndarray:
    """The right view of a fronto-parallel plane at ``disparity`` px: x_r = x_l - d."""
    m = np.float32([[1, 0, -disparity], [0, 1, 0]])
    return cv2.warpAffine(img, m, (img.shape[1], img.shape[0]), flags=cv2.INTER_CUBIC,
                          borderMode=cv2.BORDER_REFLECT)


# ---- synthetic pairs ------------------------------------------------------------------
@pytest.mark.parametrize("d", [12.0, 23.5, 40.25])
def test_known_disparity_is_recovered_with_subpixel_precision(d):
    left = textured((120, 200))
    disp = compute_disparity(left, shifted(left, d), NO_DOWNSAMPLE)
    core = disp[10:-10, 60:-10]
    assert np.isfinite(core).mean() > 0.9
    # fixed point / 16 undone; SGBM's parabola fit leaves up to ~0.2 px of pixel locking
    assert np.nanmedian(core) == pytest.approx(d, abs=0.25)


def test_left_border_without_match_is_invalid():
    d = 30
    wide = textured((100, 160 + d), seed=1)
    left, right = wide[:, :160], wide[:, d:]  # right(x) = left(x + d)
    disp = compute_disparity(left, right, NO_DOWNSAMPLE)
    cols = np.arange(160)[None, :]
    assert not (disp > cols).any()  # no match may lie left of the right image
    # the first d columns have no true match: almost all rejected (the rest are random
    # matches, mostly at tiny disparities that the range limits drop)
    assert np.isnan(disp[:, :d]).mean() > 0.85
    np.testing.assert_allclose(disp[:, d + 8:-8], d, atol=0.1)


def test_disparity_beyond_the_search_range_is_masked():
    d = 100  # the search range is 0..63
    wide = textured((100, 240 + d), seed=2)
    disp = compute_disparity(wide[:, :240], wide[:, d:], NO_DOWNSAMPLE)
    assert np.isfinite(disp).mean() < 0.1  # the few random matches left are below 64
    assert not (disp >= 64).any()


def test_textureless_pair_gives_no_disparity():
    flat_grey = np.full((96, 128, 3), 140, np.uint8)
    gradient = np.repeat(np.linspace(60, 200, 96, dtype=np.float32)[:, None], 128, 1)
    gradient = np.repeat(gradient.astype(np.uint8)[..., None], 3, 2)  # like the sky
    for img in (flat_grey, gradient):
        assert np.isnan(compute_disparity(img, img, NO_DOWNSAMPLE)).all()


def test_downsampled_matching_reports_coarse_disparity():
    left = textured((128, 256), seed=3)
    disp = compute_disparity(left, shifted(left, 30.0), StereoParams(downsample=2,
                                                                     num_disparities=32))
    assert disp.shape == (64, 128)
    assert np.nanmedian(disp[8:-8, 40:-8]) == pytest.approx(15.0, abs=0.15)


def test_bad_input_raises():
    img = np.zeros((32, 48, 3), np.uint8)
    with pytest.raises(ValueError, match="differ in shape"):
        compute_disparity(img, img[:, :40])
    with pytest.raises(ValueError, match="uint8"):
        compute_disparity(img.astype(np.float32), img.astype(np.float32))
    with pytest.raises(ValueError, match="multiple of downsample"):
        compute_disparity(img[:31], img[:31])
    with pytest.raises(ValueError, match="multiple of 16"):
        StereoParams(num_disparities=40)
    with pytest.raises(ValueError, match="max_range_m"):
        StereoParams(min_range_m=5.0, max_range_m=2.0)
    with pytest.raises(ValueError, match="block_size"):
        StereoParams(block_size=4)


# ---- rendered scenes ------------------------------------------------------------------
@pytest.fixture(scope="module")
def flat_scene():
    scene, data = compile_scene(flat())
    renderer = NavcamRenderer(scene.model, NAVCAM)
    yield scene, data, renderer
    renderer.close()


@pytest.fixture(scope="module")
def block_scene():
    # two 0.8 m blocks 0.3 m high, 3.5 m ahead of (6, 6) along +x and along +y
    scene, data = compile_scene(blocks([(9.1, 5.6), (5.6, 9.1)], 0.8, 0.3))
    renderer = NavcamRenderer(scene.model, NAVCAM)
    yield scene, data, renderer
    renderer.close()


def world_cloud(renderer, data, params=RENDERED):
    frame = renderer.render(data)
    cloud = match(frame.left, frame.right, renderer.rig, params)
    pose = frame.world_from_rover @ renderer.rig.rover_from_left
    return to_world(cloud.points, pose), cloud


def test_reprojection_is_the_q_matrix_and_respects_the_range(flat_scene):
    rig = flat_scene[2].rig.downsampled(2)
    rng = np.random.default_rng(0)
    disp = rng.uniform(0.5, 40.0, (rig.height, rig.width)).astype(np.float32)
    disp[rng.random(disp.shape) < 0.2] = np.nan
    params = StereoParams(min_range_m=1.0, max_range_m=10.0)
    pts, pix = reproject(disp, rig, params)
    d = disp[pix[:, 0], pix[:, 1]]
    xyzw = np.column_stack([pix[:, 1], pix[:, 0], d, np.ones(len(d))]) @ rig.Q.T
    np.testing.assert_allclose(pts, xyzw[:, :3] / xyzw[:, 3:], rtol=1e-12)
    z_all = rig.focal_px * rig.baseline_m / disp
    assert len(pts) == int(np.sum((z_all >= 1.0) & (z_all <= 10.0)))
    np.testing.assert_allclose(rig.project(pts), pix[:, ::-1], atol=1e-9)
    with pytest.raises(ValueError, match="rig's size"):
        reproject(disp[1:], rig)


def test_flat_plane_is_reconstructed(flat_scene):
    scene, data, renderer = flat_scene
    place(scene, data, 3.0, 6.0, 0.0)
    pts, cloud = world_cloud(renderer, data)
    h, w = cloud.disparity.shape
    assert len(pts) > 0.5 * h * w  # most of the ground is matched
    dist = np.hypot(pts[:, 0] - 3.0, pts[:, 1] - 6.0)
    near = dist < 6.0
    assert near.sum() > 0.3 * h * w
    assert abs(np.median(pts[near, 2])) < 0.01
    assert np.sqrt(np.mean(pts[near, 2] ** 2)) < 0.03
    assert (pts[:, 0] > 3.0).all()  # everything seen lies ahead of the rover


def fused(renderer, data, fusion_params=None) -> MapFusion:
    fusion = MapFusion((240, 240), 0.05, (0.0, 0.0), fusion_params)
    pts, _ = world_cloud(renderer, data)
    fusion.integrate(pts, np.random.default_rng(0))
    return fusion


def block_height(fusion: MapFusion, x0: float, y0: float, side: float) -> float:
    g = fusion.grid
    rc = g.world_to_cell(np.array([[x0 + 0.2, y0 + 0.2], [x0 + side - 0.2, y0 + side - 0.2]]))
    top = g["elevation"][rc[0, 0]:rc[1, 0] + 1, rc[0, 1]:rc[1, 1] + 1]
    assert np.isfinite(top).mean() > 0.5
    return float(np.nanmedian(top))


def test_block_of_known_height_appears_in_its_cell(block_scene):
    scene, data, renderer = block_scene
    place(scene, data, 6.0, 6.0, 0.0)
    fusion = fused(renderer, data)
    assert block_height(fusion, 9.1, 5.6, 0.8) == pytest.approx(0.3, abs=0.03)
    g = fusion.grid
    ground = g["elevation"][g.world_to_cell(np.array([8.5, 6.0]))[0],
                            g.world_to_cell(np.array([8.5, 6.0]))[1]]
    assert abs(ground) < 0.03  # the ground just in front of the block stays at 0


def test_turning_by_90_degrees_turns_the_map(block_scene):
    scene, data, renderer = block_scene
    params = FusionParams(idw=None)
    place(scene, data, 6.0, 6.0, 0.0)
    east = fused(renderer, data, params)
    place(scene, data, 6.0, 6.0, YAW_90)
    north = fused(renderer, data, params)
    assert block_height(north, 5.6, 9.1, 0.8) == pytest.approx(0.3, abs=0.03)
    seen_east = east.grid["count"] > 0
    seen_north = north.grid["count"] > 0
    assert not seen_east[:, :120].any() and not seen_north[:120].any()  # nothing behind
    # the world turns +90 degrees about (6, 6), a cell corner: (x, y) -> (12 - y, x)
    turned = np.rot90(seen_east, k=-1)
    iou = (turned & seen_north).sum() / (turned | seen_north).sum()
    assert iou > 0.7


def test_all_sky_frame_leaves_the_map_untouched(flat_scene):
    scene, data, renderer = flat_scene
    place(scene, data, 3.0, 6.0, 0.0)
    fusion = fused(renderer, data)
    before = {k: fusion.grid[k].copy() for k in fusion.grid}
    place(scene, data, 3.0, 6.0, 0.0, pitch=-math.radians(60.0))  # nose up: only sky
    frame = renderer.render(data, segmentation=True)
    assert (frame.segmentation[..., 0] < 0).all()
    pts, cloud = world_cloud(renderer, data)
    assert pts.shape == (0, 3) and cloud.pixels.shape == (0, 2)
    update = fusion.integrate(pts, np.random.default_rng(1))
    assert update.points == 0
    for k, v in before.items():
        np.testing.assert_array_equal(fusion.grid[k], v)


def test_textureless_ground_yields_an_empty_cloud():
    scene, data = compile_scene(flat(size_m=8.0), textured=False)
    with NavcamRenderer(scene.model, NAVCAM) as renderer:
        place(scene, data, 2.0, 4.0, 0.0)
        pts, _ = world_cloud(renderer, data)
    assert len(pts) == 0


# ---- poses --------------------------------------------------------------------------
def test_pose_noise_is_seeded_rigid_and_zero_when_off():
    pose = np.eye(4)
    pose[:3, 3] = [1.0, 2.0, 3.0]
    np.testing.assert_allclose(perturb_pose(pose, PoseNoise(), np.random.default_rng(0)), pose)
    noise = PoseNoise(translation_m=0.05, rotation_deg=1.0)
    a = perturb_pose(pose, noise, np.random.default_rng(7))
    b = perturb_pose(pose, noise, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a[:3, :3] @ a[:3, :3].T, np.eye(3), atol=1e-12)
    assert 0.0 < np.linalg.norm(a[:3, 3] - pose[:3, 3]) < 0.5
    with pytest.raises(ValueError, match="rotation_deg"):
        PoseNoise(rotation_deg=-1.0)


def test_to_world_applies_the_pose_and_checks_shapes():
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # +90 degrees about z
    pose[:3, 3] = [10.0, 0.0, 1.0]
    np.testing.assert_allclose(to_world(np.array([[1.0, 0.0, 0.0]]), pose), [[10.0, 1.0, 1.0]])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        to_world(np.zeros((4, 2)), pose)
    with pytest.raises(ValueError, match="world_from_frame"):
        to_world(np.zeros((4, 3)), np.eye(3))
