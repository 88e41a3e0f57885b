"""Incremental map fusion: the section 3.2 rule over all points so far (against a brute
force reference), the per-cell cap, untouched cells, the IDW refill, empty frames."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marstta.core.classes import UNKNOWN_LABEL
from marstta.tta import (
    SPREAD,
    CloudFilterParams,
    FusionParams,
    GridMap,
    IDWParams,
    MapFusion,
    idw_fill,
    project_to_grid,
    voxel_downsample,
)

RES = 0.1
SHAPE = (40, 50)
#: no RANSAC and voxels far below the point spacing: every point is kept
RAW = FusionParams(ransac_filter=False, cloud=CloudFilterParams(voxel_size_m=1e-3),
                   max_points_per_cell=10_000, idw=None)


def cloud(rng: np.random.Generator, n: int, lo=(0.0, 0.0), hi=(5.0, 4.0)) -> tuple:
    """Random points (n, 3) inside [lo, hi] in x, y (so far apart that two rarely share a
    1 mm voxel) with random heights and labels."""
    xy = rng.uniform(lo, hi, (n, 2))
    z = rng.uniform(-0.3, 0.3, n)
    return np.column_stack([xy, z]), rng.integers(0, 9, n).astype(np.uint8)


def reference(frames) -> GridMap:
    """The section 3.2 projection of all frames' points at once."""
    pts = np.concatenate([f[0] for f in frames])
    lab = np.concatenate([f[1] for f in frames])
    return project_to_grid(pts, GridMap(SHAPE, RES), lab)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_frames=st.integers(1, 4),
       n=st.integers(1, 400))
def test_fused_cells_follow_the_section_3_2_rule_over_all_points(seed, n_frames, n):
    rng = np.random.default_rng(seed)
    frames = [cloud(rng, n, hi=(rng.uniform(0.5, 5.0), rng.uniform(0.5, 4.0)))
              for _ in range(n_frames)]
    fusion = MapFusion(SHAPE, RES, params=RAW)
    for pts, lab in frames:
        fusion.integrate(pts, rng, lab)
    ref = reference(frames)
    g = fusion.grid
    np.testing.assert_array_equal(g["count"], ref["count"])
    np.testing.assert_array_equal(g["elevation"], ref["elevation"])
    np.testing.assert_array_equal(g["label"], ref["label"])
    np.testing.assert_array_equal(fusion.measured_elevation, ref["elevation"])
    # spread: standard deviation of each cell's heights
    pts = np.concatenate([f[0] for f in frames])
    rc = g.world_to_cell(pts[:, :2])
    r, c = rc[0]
    same = (rc == rc[0]).all(axis=1)
    assert g[SPREAD][r, c] == pytest.approx(np.std(pts[same, 2]), abs=1e-6)
    assert np.isnan(g[SPREAD][g["count"] == 0]).all()


def test_cells_keep_only_their_newest_points():
    fusion = MapFusion(SHAPE, RES, params=FusionParams(
        ransac_filter=False, max_points_per_cell=3, idw=None))
    rng = np.random.default_rng(0)
    for h in (5.0, 1.0, 2.0, 4.0, 3.0):  # one point per frame, all in cell (2, 3)
        fusion.integrate(np.array([[0.35, 0.25, h]]), rng)
    g = fusion.grid
    assert g["count"][2, 3] == 5  # every observation counted
    assert g["elevation"][2, 3] == 3.0  # median of the newest three: 2, 4, 3
    assert g[SPREAD][2, 3] == pytest.approx(np.std([2.0, 4.0, 3.0]))
    assert fusion.stored_points == 3


def test_storage_is_bounded_and_compaction_keeps_the_result():
    cap = 2
    fusion = MapFusion((10, 10), RES, params=FusionParams(
        ransac_filter=False, max_points_per_cell=cap, idw=None,
        cloud=CloudFilterParams(voxel_size_m=1e-4)))
    rng = np.random.default_rng(3)
    frames = []
    for _ in range(4):  # 4 x 30000 points into 100 cells: the store must compact
        xy = rng.uniform(0.0, 1.0, (30_000, 2))
        pts = np.column_stack([np.round(xy, 4) + 5e-5, rng.uniform(0.0, 1.0, 30_000)])
        frames.append(voxel_downsample(pts, 1e-4)[0])  # the order the store sees
        fusion.integrate(pts, rng)
    assert fusion.stored_points <= cap * 100
    # reference: the last two points of each cell, in arrival order (voxel order in a frame)
    allp = np.concatenate(frames)
    rc = np.floor(allp[:, :2] / RES).astype(int)
    cell = rc[:, 1] * 10 + rc[:, 0]
    expect = np.full(100, np.nan)
    for k in range(100):  # a small brute-force reference
        z = allp[cell == k, 2][-cap:]
        expect[k] = np.sort(z)[len(z) // 2]
    np.testing.assert_array_equal(fusion.grid["elevation"].ravel(), expect.astype(np.float32))


def test_a_frame_touches_only_the_cells_it_covers():
    params = FusionParams(ransac_filter=False, idw=IDWParams(radius_m=0.3, k=64))
    fusion = MapFusion(SHAPE, RES, params=params)
    rng = np.random.default_rng(1)
    fusion.integrate(cloud(rng, 300, (0.0, 0.0), (1.5, 1.5))[0], rng)
    before = {k: fusion.grid[k].copy() for k in fusion.grid}
    update = fusion.integrate(cloud(rng, 300, (3.0, 2.5), (4.5, 3.9))[0], rng)
    r0, r1, c0, c1 = update.window
    assert r0 >= int(2.5 / RES) - 3 and c0 >= int(3.0 / RES) - 3  # radius 0.3 m = 3 cells
    outside = np.ones(SHAPE, bool)
    outside[r0:r1, c0:c1] = False
    for k, v in before.items():
        np.testing.assert_array_equal(fusion.grid[k][outside], v[outside])
    assert np.isfinite(fusion.grid["elevation"][int(3.0 / RES), int(3.5 / RES)])


def test_incremental_fill_equals_filling_the_whole_map():
    idw = IDWParams(radius_m=0.3, k=64)  # k covers the radius: no ties at the k-th cell
    fusion = MapFusion(SHAPE, RES, params=FusionParams(ransac_filter=False, idw=idw))
    rng = np.random.default_rng(2)
    for lo, hi in (((0.0, 0.0), (2.0, 2.0)), ((1.5, 1.0), (4.0, 3.0)), ((3.0, 0.2), (5.0, 1.0))):
        pts, lab = cloud(rng, 60, lo, hi)
        fusion.integrate(pts, rng, lab)
    labels = fusion.grid["label"].copy()
    labels[fusion.grid["count"] == 0] = UNKNOWN_LABEL
    full, full_lab = idw_fill(fusion.measured_elevation, RES, idw, labels.astype(np.uint8))
    np.testing.assert_allclose(fusion.grid["elevation"], full, rtol=0, atol=1e-6)
    filled = np.isfinite(full) & (fusion.grid["count"] == 0)
    assert filled.any()
    # a filled cell takes the label of a nearest measured cell (any of them, on ties)
    known = np.argwhere(fusion.grid["count"] > 0)
    targets = np.argwhere(filled)
    d2 = ((targets[:, None, :] - known[None, :, :]) ** 2).sum(axis=2)
    nearest = d2 == d2.min(axis=1, keepdims=True)
    got = fusion.grid["label"][filled]
    ok = (labels[known[:, 0], known[:, 1]][None, :] == got[:, None]) & nearest
    assert ok.any(axis=1).all()
    np.testing.assert_array_equal(np.isnan(fusion.grid["elevation"]), np.isnan(full))


def test_empty_and_outside_clouds_change_nothing():
    fusion = MapFusion(SHAPE, RES)
    rng = np.random.default_rng(4)
    fusion.integrate(cloud(rng, 200)[0], rng)
    before = {k: fusion.grid[k].copy() for k in fusion.grid}
    assert fusion.integrate(np.zeros((0, 3)), rng).points == 0
    assert fusion.integrate(np.array([[-3.0, 1.0, 0.0], [1.0, 99.0, 0.0]]), rng).points == 0
    for k, v in before.items():
        np.testing.assert_array_equal(fusion.grid[k], v)


def test_ransac_drops_floating_mismatches():
    rng = np.random.default_rng(5)
    pts, _ = cloud(rng, 3000, hi=(2.0, 2.0))
    pts[:, 2] *= 0.05  # nearly flat ground
    outliers = np.array([[0.55, 0.55, 1.5], [1.35, 0.45, -1.2]])
    fusion = MapFusion(SHAPE, RES, params=FusionParams(idw=None))
    fusion.integrate(np.vstack([pts, outliers]), rng)
    assert np.nanmax(np.abs(fusion.grid["elevation"])) < 0.05


def test_bad_input_raises():
    with pytest.raises(ValueError, match="max_points_per_cell"):
        FusionParams(max_points_per_cell=0)
    with pytest.raises(ValueError, match="idw"):
        FusionParams(idw=3)
    fusion = MapFusion(SHAPE, RES)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="NaN"):
        fusion.integrate(np.array([[0.1, 0.1, np.nan]]), rng)
    with pytest.raises(ValueError, match="shape"):
        fusion.integrate(np.zeros((3, 2)), rng)
    with pytest.raises(ValueError, match="class ids"):
        fusion.integrate(np.zeros((1, 3)) + 0.1, rng, np.array([42], np.uint8))
