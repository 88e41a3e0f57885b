"""The Navcam rig model, its rendering (culled visual tiles), the ground-truth pixel labels
and the mapper."""

from __future__ import annotations

import math
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from navcam_scenes import NAVCAM, PIXELS, TEXEL_M, blocks, centres, compile_scene, flat, place

from marstta.core.classes import UNKNOWN_LABEL, TerrainClass
from marstta.core.rover import RoverSpec
from marstta.envs import SceneSettings, build_scene, terrain_texture
from marstta.envs.navcam import (
    NavcamParams,
    NavcamRenderer,
    TileCuller,
    rig_from_model,
    set_rover_pose,
)
from marstta.envs.navcam_labels import pixel_labels
from marstta.envs.navcam_mapper import NavcamMapper, NavcamMapperParams
from marstta.envs.rover import ROVER_XML
from marstta.envs.terrain import Terrain
from marstta.tta.camera import StereoRig
from marstta.tta.stereo import PoseNoise, StereoParams, to_world
from marstta.viz.navcam_figures import build_navcam_map, write_navcam_figures

FULL_RES = StereoParams(downsample=1, num_disparities=64)


def strips() -> Terrain:
    """Flat soil with class strips across the whole width: sand x in [4, 5), bedrock
    [5, 6), trace [6, 7)."""
    x, _ = centres()
    lab = np.full(x.shape, TerrainClass.SOIL, np.uint8)
    lab[(x >= 4.0) & (x < 5.0)] = TerrainClass.SAND
    lab[(x >= 5.0) & (x < 6.0)] = TerrainClass.BEDROCK
    lab[(x >= 6.0) & (x < 7.0)] = TerrainClass.TRACE
    return flat(lab)


@pytest.fixture(scope="module")
def strip_scene():
    scene, data = compile_scene(strips())
    renderer = NavcamRenderer(scene.model, NAVCAM)
    yield scene, data, renderer
    renderer.close()


def to_left(rig: StereoRig, frame, world: np.ndarray) -> np.ndarray:
    """World points (N, 3) in the left optical frame of ``frame``."""
    return to_world(world, np.linalg.inv(frame.world_from_rover @ rig.rover_from_left))


# ---- the rig ------------------------------------------------------------------------
def test_rig_matches_the_mjcf(strip_scene):
    rig = strip_scene[2].rig
    f = (PIXELS / 2) / math.tan(math.radians(45.0) / 2)
    np.testing.assert_allclose(rig.K, [[f, 0, (PIXELS - 1) / 2], [0, f, (PIXELS - 1) / 2],
                                       [0, 0, 1]])
    assert rig.baseline_m == pytest.approx(RoverSpec().navcam_baseline_m)
    np.testing.assert_allclose(rig.rover_from_left[:3, 3], [0.47, 0.21, 1.40], atol=1e-9)
    down = math.radians(30.0)  # optical axis: forward and 30 degrees down
    np.testing.assert_allclose(rig.rover_from_left[:3, 2], [math.cos(down), 0, -math.sin(down)],
                               atol=1e-7)
    np.testing.assert_allclose(rig.rover_from_left[:3, 0], [0, -1, 0], atol=1e-7)  # x right


def test_q_reprojects_a_projected_pair(strip_scene):
    rig = strip_scene[2].rig
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-2, 2, 50), rng.uniform(-1, 1, 50), rng.uniform(2, 15, 50)])
    ul = rig.project(pts)
    ur = rig.project(pts - [rig.baseline_m, 0.0, 0.0])  # the right camera sits at +x
    np.testing.assert_allclose(ul[:, 1], ur[:, 1])  # rectified: same rows
    uvd1 = np.column_stack([ul, ul[:, 0] - ur[:, 0], np.ones(50)])
    xyzw = uvd1 @ rig.Q.T
    np.testing.assert_allclose(xyzw[:, :3] / xyzw[:, 3:], pts, rtol=1e-9)


def test_downsampled_rig_sees_block_centres(strip_scene):
    rig = strip_scene[2].rig
    pts = np.array([[0.3, -0.2, 4.0], [-1.0, 0.5, 7.0]])
    coarse = rig.downsampled(3)
    assert (coarse.width, coarse.height) == (PIXELS // 3, PIXELS // 3)
    np.testing.assert_allclose(coarse.project(pts), (rig.project(pts) - 1.0) / 3.0)
    with pytest.raises(ValueError, match="multiple"):
        rig.downsampled(5)


def test_rendered_depth_back_projects_onto_the_ground(strip_scene):
    """Checks K (focal length and principal point) and the mounting against the renderer."""
    scene, data, renderer = strip_scene
    place(scene, data, 2.0, 6.0, 0.4)
    frame = renderer.render(data, depth=True, segmentation=True)
    ground = frame.segmentation[..., 0] == scene.hfield_geom
    assert ground.mean() > 0.9
    pts = to_world(renderer.rig.rays()[ground] * frame.depth[ground, None],
                   frame.world_from_rover @ renderer.rig.rover_from_left)
    assert np.abs(pts[:, 2]).max() < 2e-3


def test_renderer_reuses_one_context_and_is_deterministic(strip_scene):
    scene, data, renderer = strip_scene
    place(scene, data, 2.0, 6.0, 0.0)
    a, b = renderer.render(data), renderer.render(data)
    np.testing.assert_array_equal(a.left, b.left)
    assert a.left.shape == (PIXELS, PIXELS, 3) and a.left.dtype == np.uint8
    assert a.depth is None and a.segmentation is None
    assert not np.array_equal(a.left, a.right)  # two viewpoints


def test_bad_rigs_and_settings_raise(strip_scene):
    model = strip_scene[0].model
    with pytest.raises(ValueError, match=r"\+x axis"):
        rig_from_model(model, NavcamParams(left_camera="navcam_right",
                                                 right_camera="navcam_left"))
    with pytest.raises(ValueError, match="fixed"):
        rig_from_model(model, NavcamParams(right_camera="chase"))
    with pytest.raises(ValueError, match="lacks"):
        rig_from_model(model, NavcamParams(left_camera="nope"))
    with pytest.raises(ValueError, match="offscreen"):
        NavcamRenderer(model, NavcamParams(PIXELS * 2, PIXELS * 2))
    with pytest.raises(ValueError, match="width"):
        NavcamParams(width=8)
    with pytest.raises(ValueError, match="draw_range_m"):
        NavcamParams(draw_range_m=0.0)
    with pytest.raises(ValueError, match="msaa_samples"):
        NavcamParams(msaa_samples=-1)
    with pytest.raises(ValueError, match="draw_margin_m"):
        NavcamMapperParams(draw_margin_m=-1.0)


# ---- culling of the visual tiles ------------------------------------------------------
CULL_SIZE_M = 16.0


@pytest.fixture(scope="module")
def tiled_scenes():
    """Rock blocks on a 16 m terrain, as 2 m visual tiles (64) and as one drawn hfield."""
    terrain = blocks([(9.0, 9.5), (11.0, 7.0), (6.5, 10.5)], 0.8, 0.4, size_m=CULL_SIZE_M)
    tex = terrain_texture(terrain, texel_size_m=TEXEL_M, seed=1)
    out = {}
    for tile in (2.0, None):
        scene = build_scene(terrain, SceneSettings(offscreen_size=PIXELS, visual_tile_m=tile),
                            tex)
        data = scene.new_data()
        place(scene, data, 8.0, 8.0, 0.7)  # mid-terrain, looking at the rocks
        out[tile] = (scene, data)
    return out


def _frames(scene, data, cull: bool, draw_range_m=None):
    with NavcamRenderer(scene.model, replace(NAVCAM, draw_range_m=draw_range_m)) as r:
        r.culler.enabled = r.culler.enabled and cull
        frame = r.render(data, depth=True, segmentation=True)
        return frame, r.last_drawn


def test_culled_render_equals_the_render_of_every_tile(tiled_scenes):
    scene, data = tiled_scenes[2.0]
    full, _ = _frames(scene, data, cull=False)
    culled, drawn = _frames(scene, data, cull=True)
    assert len(scene.tile_geoms) == 64 and drawn.sum() <= 20  # most tiles dropped
    for name in ("left", "right", "depth", "segmentation"):
        np.testing.assert_array_equal(getattr(culled, name), getattr(full, name), err_msg=name)
    ground = full.segmentation[..., 0] == scene.hfield_geom  # tiles report as the hfield
    assert ground.mean() > 0.5
    # drawn to 6 m: the same wherever the full render is nearer, sky (or rover) beyond
    near, near_drawn = _frames(scene, data, cull=True, draw_range_m=6.0)
    assert near_drawn.sum() < drawn.sum()
    within = full.depth <= 6.0
    np.testing.assert_array_equal(near.left[within], full.left[within])
    np.testing.assert_array_equal(near.depth[within], full.depth[within])
    far = ground & (full.depth > 6.0 + 2.0 * math.sqrt(2.0) + 0.2)  # beyond any tile kept
    assert far.sum() > 100 and (near.segmentation[..., 0][far] != scene.hfield_geom).all()


def test_tiles_draw_what_the_physics_hfield_drew(tiled_scenes):
    (tiled, data), (plain, plain_data) = tiled_scenes[2.0], tiled_scenes[None]
    new, _ = _frames(tiled, data, cull=True)
    old, drawn = _frames(plain, plain_data, cull=True)
    assert drawn is None  # one geom: nothing to cull
    np.testing.assert_array_equal(new.segmentation, old.segmentation)  # no cracks, same ids
    np.testing.assert_allclose(new.depth, old.depth, rtol=1e-5, atol=1e-5)  # same surface
    # the texture: the same texels, each tile's registered within a quarter texel
    diff = np.abs(new.left.astype(int) - old.left.astype(int))
    assert diff.mean() < 4.0
    assert np.abs(new.left.mean(axis=(0, 1)) - old.left.mean(axis=(0, 1))).max() < 0.5


def test_no_culling_when_a_light_casts_shadows(tiled_scenes):
    scene, _ = tiled_scenes[2.0]
    model = scene.model
    assert TileCuller(model).enabled
    saved = model.light_castshadow.copy()
    try:
        model.light_castshadow[:] = 1
        assert not TileCuller(model).enabled
    finally:
        model.light_castshadow[:] = saved
    assert not TileCuller(tiled_scenes[None][0].model).enabled  # no tiles


def test_renderer_keeps_the_models_sample_count(tiled_scenes):
    model = tiled_scenes[2.0][0].model
    before = model.vis.quality.offsamples
    with NavcamRenderer(model, replace(NAVCAM, msaa_samples=2)):
        pass
    assert model.vis.quality.offsamples == before


def test_mapper_draws_to_a_margin_beyond_the_stereo_range():
    p = NavcamMapperParams(stereo=StereoParams(max_range_m=7.0))
    assert p.drawn_navcam().draw_range_m == pytest.approx(10.0)
    assert replace(p, draw_margin_m=None).drawn_navcam().draw_range_m is None
    own = replace(p, navcam=NavcamParams(draw_range_m=4.0))
    assert own.drawn_navcam().draw_range_m == 4.0


# ---- labels ---------------------------------------------------------------------------
def test_labels_of_known_ground_points(strip_scene):
    scene, data, renderer = strip_scene
    place(scene, data, 2.0, 6.0, 0.0)
    frame = renderer.render(data, depth=True, segmentation=True)
    labels = pixel_labels(frame, renderer, scene.physics_terrain, scene.hfield_geom)
    world = np.array([[7.5, 6.0, 0.0], [4.5, 6.0, 0.0], [5.5, 6.3, 0.0], [6.5, 5.8, 0.0]])
    uv = np.round(renderer.rig.project(to_left(renderer.rig, frame, world))).astype(int)
    assert ((uv >= 0) & (uv < PIXELS)).all()
    expect = [TerrainClass.SOIL, TerrainClass.SAND, TerrainClass.BEDROCK, TerrainClass.TRACE]
    np.testing.assert_array_equal(labels[uv[:, 1], uv[:, 0]], expect)
    # the strips run across the image; beyond the 12 m terrain the camera sees sky
    assert set(np.unique(labels)) <= {int(c) for c in expect} | {TerrainClass.SKY}


def test_sky_is_labelled_from_segmentation(strip_scene):
    scene, data, renderer = strip_scene
    place(scene, data, 2.0, 6.0, 0.0, pitch=-math.radians(30.0))  # optical axis level
    frame = renderer.render(data, depth=True, segmentation=True)
    labels = pixel_labels(frame, renderer, scene.physics_terrain, scene.hfield_geom)
    assert (labels[0] == TerrainClass.SKY).all()
    assert not (labels[-1] == TerrainClass.SKY).any()
    np.testing.assert_array_equal(labels == TerrainClass.SKY, frame.segmentation[..., 0] < 0)


def test_rover_body_and_unknown_geoms():
    import mujoco

    spec = mujoco.MjSpec.from_file(str(ROVER_XML))
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[6, 6, 0.1])
    spec.worldbody.add_geom(name="post", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1],
                            pos=[2.4, 0.21, 0.1])
    chassis = spec.body("chassis")  # a bracket on the rover in front of the left camera
    chassis.add_geom(name="bracket", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, 0.04],
                     pos=[1.2, 0.21, 0.98])
    model = spec.compile()
    data = mujoco.MjData(model)
    set_rover_pose(model, data, np.array([0.0, 0.0, 0.5]), 0.0)
    terrain = Terrain(height=np.zeros((120, 120)), labels=np.full((120, 120), 7, np.uint8),
                      resolution=0.1, origin=(-6.0, -6.0))
    with NavcamRenderer(model, NavcamParams(96, 96)) as renderer:
        rig = renderer.rig
        frame = renderer.render(data, depth=True, segmentation=True)
        labels = pixel_labels(frame, renderer, terrain, model.geom("ground").id)
    for point, expect in (([1.2, 0.21, 1.48], TerrainClass.ROVER),
                          ([2.4, 0.21, 0.1], UNKNOWN_LABEL),
                          ([3.5, 0.6, 0.0], TerrainClass.SAND)):
        u, v = np.round(rig.project(to_left(rig, frame, np.array([point])))[0]).astype(int)
        assert labels[v, u] == expect
    with pytest.raises(ValueError, match="depth"):
        pixel_labels(replace(frame, depth=None), renderer, terrain, 0)


# ---- the mapper -----------------------------------------------------------------------
def mapper(scene, data, terrain, seed=0, **kw) -> NavcamMapper:
    params = NavcamMapperParams(navcam=NAVCAM, stereo=FULL_RES, **kw)
    return NavcamMapper(scene.model, data, terrain, params, np.random.default_rng(seed))


def test_mapper_builds_a_labelled_map(strip_scene):
    scene, data, _ = strip_scene
    terrain = scene.physics_terrain
    place(scene, data, 2.0, 6.0, 0.0)
    m = mapper(scene, data, terrain, oracle_labels="pixels")
    try:
        grid = m.update()
    finally:
        m.close()
    assert grid.shape == terrain.shape and grid.origin == terrain.origin
    seen = grid["count"] > 0
    assert seen.sum() > 1000
    x, y = centres()
    near = seen & (np.hypot(x - 2.0, y - 6.0) < 4.0)  # 192 px: depth noise grows with range
    assert near.sum() > 1000
    assert np.abs(grid["elevation"][near]).max() < 0.06
    assert np.sqrt(np.mean(grid["elevation"][near] ** 2)) < 0.015
    assert (grid["label"][seen] == terrain.labels[seen]).mean() > 0.9


def test_a_mast_survey_maps_the_ground_all_round(strip_scene):
    """The mast turns through 4 x 90 degrees: the ground behind and beside the rover is
    mapped as accurately as the ground ahead, with its classes, and the rover's own
    deck and wheels (in view looking back) leave no points."""
    scene, data, renderer = strip_scene
    terrain = scene.physics_terrain
    place(scene, data, 6.0, 6.0, 0.0)
    m = mapper(scene, data, terrain, oracle_labels="pixels", panorama_frames=4,
               rover_clearance_m=1.2)
    try:
        grid = m.survey()
        assert m.last_frame.pan_rad == pytest.approx(-math.pi / 2)  # 0, 90, 180, -90 deg
    finally:
        m.close()
    seen = grid["count"] > 0
    x, y = centres()
    dist = np.hypot(x - 6.0, y - 6.0)
    assert not seen[dist < 1.2].any()
    near = seen & (dist < 4.0)
    for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):  # each quarter round the rover
        quarter = near & ((x - 6.0) * dx + (y - 6.0) * dy > np.abs((x - 6.0) * dy
                                                                  - (y - 6.0) * dx))
        assert quarter.sum() > 300, (dx, dy)
        assert np.sqrt(np.mean(grid["elevation"][quarter] ** 2)) < 0.015
        assert (grid["label"][quarter] == terrain.labels[quarter]).mean() > 0.9
    # a full turn of the mast is no turn; a half turn about the mast axis (midway between
    # the cameras) swaps their sides and makes them look back
    np.testing.assert_allclose(renderer.mast_pose(2 * math.pi), np.eye(4), atol=1e-12)
    ahead = renderer.rig.rover_from_left
    back = renderer.mast_pose(math.pi) @ ahead
    np.testing.assert_allclose(back[:2, 3], [ahead[0, 3], -ahead[1, 3]], atol=1e-12)
    np.testing.assert_allclose(back[:2, 2], -ahead[:2, 2], atol=1e-12)
    with pytest.raises(ValueError, match="panorama_frames"):
        NavcamMapperParams(panorama_frames=0)


def panorama(x: float, y: float, n: int) -> list[tuple[float, float, float]]:
    """``n`` rover poses (x, y, yaw) turning on the spot through a full circle."""
    return [(x, y, 2.0 * math.pi * k / n) for k in range(n)]


def worst_sector(grid, x0: float, y0: float, r0: float = 2.5, r1: float = 5.0) -> float:
    """The largest share of unmapped cells in a 2 degree sector of the ring between r0 and
    r1 metres of (x0, y0): near 1 where a strip between frames went unseen."""
    rows, cols = np.mgrid[:grid.shape[0], :grid.shape[1]]
    x = grid.origin[0] + (cols + 0.5) * grid.resolution
    y = grid.origin[1] + (rows + 0.5) * grid.resolution
    dist = np.hypot(x - x0, y - y0)
    ring = (dist > r0) & (dist < r1)
    sector = (np.degrees(np.arctan2(y - y0, x - x0)) % 360.0 // 2.0).astype(int)
    unseen = grid["count"] == 0
    return max(float(unseen[ring & (sector == k)].mean()) for k in range(180))


def test_the_survey_leaves_no_unseen_strip():
    """The env's survey takes as many frames as close the strips between them (11 at the
    env's Navcam): no 2 degree sector between 2.5 and 5 m of the rover goes unmapped
    (measured: at most 0.33 of a sector's cells, the stereo's sampling holes). Eight 45
    degree frames (the old default) leave a strip about a baseline wide unseen between
    each pair (a sector 0.70 unmapped): the cameras sit either side of the mast axis, so
    the frames' edges run parallel."""
    env = gym.make("MarsTTA-v0", difficulty="medium", perception="navcam",
                   classifier="oracle")
    try:
        worst = {}
        for frames in (None, 8):
            env.reset(seed=3)
            base = env.unwrapped
            m = base.perception.mapper
            if frames is not None:
                m.params = replace(m.params, panorama_frames=frames)
                m.reset()
                m.survey()
            worst[frames] = (m.panorama_frames(), worst_sector(m.grid, *base.rover_pose()[:2]))
    finally:
        env.close()
    assert worst[None][0] > 8 and worst[None][1] < 0.5, worst
    assert worst[8][1] > 0.6, worst


def constant(cls: int):
    """A labeller that calls every pixel ``cls``."""
    return lambda image: np.full(image.shape[:2], cls, np.uint8)


def test_mapper_takes_classifier_labels_and_checks_them(strip_scene):
    scene, data, _ = strip_scene
    place(scene, data, 2.0, 6.0, 0.0)
    m = mapper(scene, data, scene.physics_terrain)
    try:
        seen_by = []

        def bedrock(image):
            seen_by.append(image.copy())
            return constant(TerrainClass.BEDROCK)(image)

        grid = m.update(bedrock)
        np.testing.assert_array_equal(seen_by[0], m.last_frame.left)  # labels the left image
        assert (grid["label"][grid["count"] > 0] == TerrainClass.BEDROCK).all()
        before = grid["count"].copy()
        np.testing.assert_array_equal(m.update(constant(TerrainClass.SKY))["count"], before)
        m.reset()
        assert (m.grid["count"] == 0).all() and np.isnan(m.grid["elevation"]).all()
        with pytest.raises(ValueError, match="labeller must return"):
            m.update(lambda image: np.zeros((10, 10), np.uint8))
        with pytest.raises(ValueError, match="class ids"):
            m.update(constant(77))
    finally:
        m.close()


def test_pose_noise_is_seeded_and_shifts_the_map(strip_scene):
    scene, data, _ = strip_scene
    place(scene, data, 2.0, 6.0, 0.0)
    noise = PoseNoise(translation_m=0.05, rotation_deg=0.5)
    maps = []
    for seed, n in ((3, noise), (3, noise), (3, PoseNoise())):
        m = mapper(scene, data, scene.physics_terrain, seed=seed, pose_noise=n)
        try:
            maps.append(m.update()["elevation"].copy())
        finally:
            m.close()
    np.testing.assert_array_equal(maps[0], maps[1])
    assert not np.array_equal(maps[0], maps[2], equal_nan=True)


def test_panorama_maps_all_around_and_figures_are_written(tmp_path):
    terrain = strips()
    paths = write_navcam_figures(tmp_path, terrain, poses=panorama(6.0, 6.0, 4), size=96)
    assert [p.name for p in paths] == ["navcam_stereo.png", "navcam_map.png", "navcam_cost.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    mp = build_navcam_map(terrain, panorama(6.0, 6.0, 4),
                          NavcamMapperParams(navcam=NavcamParams(96, 96), stereo=FULL_RES))
    try:
        seen = mp.grid["count"] > 0
    finally:
        mp.close()
    x, y = centres()
    for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1)):  # ahead in each of the 4 headings
        ahead = ((x - 6.0) * dx + (y - 6.0) * dy) > np.abs((x - 6.0) * dy - (y - 6.0) * dx)
        assert seen[ahead].sum() > 200


def test_the_gl_context_holds_no_triangles_of_the_hidden_physics_hfield(tiled_scenes):
    from marstta.envs.navcam import _render_model

    tiled, plain = tiled_scenes[2.0][0], tiled_scenes[None][0]
    hf = tiled.model.geom_dataid[tiled.hfield_geom]
    view = _render_model(tiled.model, 0)
    assert (view.hfield_nrow[hf], view.hfield_ncol[hf]) == (2, 2)
    assert tiled.model.hfield_nrow[hf] == 320 and view.vis.quality.offsamples == 0
    tiles = tiled.model.geom_dataid[np.array(tiled.tile_geoms)]
    np.testing.assert_array_equal(view.hfield_nrow[tiles], tiled.model.hfield_nrow[tiles])
    drawn = _render_model(plain.model, None)  # the old scene draws its physics hfield
    np.testing.assert_array_equal(drawn.hfield_nrow, plain.model.hfield_nrow)
    assert drawn.vis.quality.offsamples == plain.model.vis.quality.offsamples
