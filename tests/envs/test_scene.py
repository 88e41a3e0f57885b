"""Terrain -> MuJoCo scene: heightfield heights and row order, texture, rover geometry."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from marstta.core.classes import CLASS_COLORS, TerrainClass
from marstta.core.rover import RoverSpec
from marstta.envs import rendering
from marstta.envs.rover import STEERED, WHEELS, check_model, wheel_commands
from marstta.envs.scene import SceneSettings, build_scene, hfield_data
from marstta.envs.terrain import Terrain

ROVER = RoverSpec()


def _wavy(res: float, origin=(-3.0, 2.0)) -> Terrain:
    rows, cols = int(6.0 / res), int(8.0 / res)
    x = (np.arange(cols) + 0.5) * res
    y = (np.arange(rows) + 0.5) * res
    h = 0.4 * np.sin(0.8 * x)[None, :] + 0.15 * y[:, None] + 0.05 * np.cos(x[None, :] + y[:, None])
    labels = np.zeros((rows, cols), np.uint8)
    labels[: rows // 3] = TerrainClass.SAND  # low y is sand
    labels[:, -cols // 4:] = TerrainClass.BEDROCK  # high x is bedrock
    return Terrain(height=h, labels=labels, resolution=res, origin=origin)


def _ray_height(model, data, xy) -> float:
    geomid = np.zeros(1, np.int32)
    top = 20.0
    group = np.array([1, 0, 0, 0, 0, 0], np.uint8)  # the terrain only (group 0)
    dist = mujoco.mj_ray(model, data, np.array([xy[0], xy[1], top]), np.array([0, 0, -1.0]),
                         group, 1, -1, geomid)
    assert geomid[0] == model.geom("terrain").id
    return top - dist


@pytest.mark.parametrize("res", [0.05, 0.025])
def test_ray_hits_terrain_height_within_1cm(res):
    terrain = _wavy(res)
    scene = build_scene(terrain)
    assert scene.physics_terrain.resolution == pytest.approx(0.05)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-2.9, 4.9, 25), rng.uniform(2.1, 7.9, 25)])
    for p in pts:
        assert _ray_height(scene.model, data, p) == pytest.approx(terrain.height_at(p), abs=0.01)


def test_rows_run_along_y():
    # a single tall cell at the top-left (high y, low x) of an otherwise flat terrain
    h = np.zeros((40, 60))
    h[35, 5] = 1.0
    t = Terrain(height=h, labels=np.zeros(h.shape, np.uint8), resolution=0.05)
    scene = build_scene(t)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    peak = (5.5 * 0.05, 35.5 * 0.05)
    assert _ray_height(scene.model, data, peak) == pytest.approx(1.0, abs=1e-3)
    assert _ray_height(scene.model, data, (peak[0], 40 * 0.05 - peak[1])) == pytest.approx(0.0,
                                                                                       abs=1e-3)


def test_hfield_data_normalised():
    h = np.array([[1.0, 2.0], [3.0, 5.0]])
    data, z0, span = hfield_data(h)
    assert (z0, span) == (1.0, 4.0)
    np.testing.assert_allclose(data, [0.0, 0.25, 0.5, 1.0])
    data, z0, span = hfield_data(np.full((3, 3), 2.0))  # flat still gets a range
    assert span > 0 and np.all(data == 0.0)


def test_texture_holds_the_class_colours_in_mujoco_row_order():
    terrain = _wavy(0.05)
    model = build_scene(terrain).model
    tex = model.texture("terrain")
    h, w = int(tex.height[0]), int(tex.width[0])
    image = model.tex_data[tex.adr[0]: tex.adr[0] + h * w * 3].reshape(h, w, 3)
    # MuJoCo's first texture row is the top (high y); the terrain's row 0 is low y
    np.testing.assert_array_equal(image[-1, 0], CLASS_COLORS[TerrainClass.SAND])
    np.testing.assert_array_equal(image[0, -1], CLASS_COLORS[TerrainClass.BEDROCK])
    np.testing.assert_array_equal(image[0, 0], CLASS_COLORS[TerrainClass.SOIL])


def test_bad_input_raises():
    with pytest.raises(ValueError, match="Terrain"):
        build_scene(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="texture"):
        build_scene(_wavy(0.05), texture=np.zeros((4, 4), np.uint8))
    with pytest.raises(ValueError, match="physics_resolution_m"):
        SceneSettings(physics_resolution_m=0.0)


def test_rover_model_matches_geometry_and_paper():
    model = build_scene(_wavy(0.05)).model
    check_model(model, ROVER)
    assert model.opt.gravity[2] == pytest.approx(-3.721)
    assert ROVER.max_steer_rad == pytest.approx(math.atan(1.5 / 5.0))  # paper eq 16
    mass = model.body_subtreemass[model.body("chassis").id]
    assert 150.0 < mass < 220.0  # a MER-class rover


@pytest.mark.parametrize("curvature", [0.2, -0.2, 0.05])
def test_wheel_commands_do_not_scrub(curvature):
    speed = 0.3
    steer, v = wheel_commands(speed, curvature, ROVER)
    xy = ROVER.wheel_xy()
    centre = np.array([0.0, 1.0 / curvature])
    heading = np.zeros(len(WHEELS))
    for i, w in enumerate(STEERED):
        heading[WHEELS.index(w)] = steer[i]
    # each wheel rolls perpendicular to its radius from the centre of rotation
    radial = xy - centre
    rolling = np.column_stack([np.cos(heading), np.sin(heading)])
    np.testing.assert_allclose(np.sum(radial * rolling, axis=1), 0.0, atol=1e-12)
    # and at the rigid-body speed of its point: |omega| * distance
    omega = speed * curvature
    np.testing.assert_allclose(v, abs(omega) * np.linalg.norm(radial, axis=1), rtol=1e-12)
    np.testing.assert_array_less(np.abs(steer), ROVER.max_steer_rad)


def test_backend_choice():
    assert rendering.choose_backend({"MUJOCO_GL": "osmesa"}) == "osmesa"
    assert rendering.choose_backend({"DISPLAY": ":0"}) is None
    assert rendering.choose_backend({}) in (None, "egl", "osmesa")
