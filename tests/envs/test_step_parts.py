"""The per-step parts of MarsTTA-v0 against brute-force references: the collision scan
(MuJoCo's own contact forces), the entrapment window, the map patch and layer lookups
(``GridMap.sample``)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_env_terrains import boulder

from marstta.core.grid import COST, ELEVATION, GridMap
from marstta.envs.map_lookup import MapPatch, layer_values
from marstta.envs.mars_env import IMPACT_FACE_DEG, MarsTTAEnv
from marstta.envs.outcomes import EntrapmentWindow


def reference_scan(env: MarsTTAEnv) -> tuple[bool, np.ndarray]:
    """(body on the ground, wheel impacts) from ``mj_contactForce``, one contact at a time."""
    m, d = env.model, env.data
    hf = env._scene.hfield_geom
    wheels = [m.geom(f"wheel_{w}").id for w in ("fl", "ml", "rl", "fr", "mr", "rr")]
    body_geoms = {m.geom("chassis_box").id, m.geom("mast").id}
    limit = env.config.impact_load_factor * env._static_load
    body, impact = False, np.zeros(6, bool)
    force = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if hf not in c.geom:
            continue
        other = c.geom[1] if c.geom[0] == hf else c.geom[0]
        body |= other in body_geoms
        if other in wheels and abs(c.frame[2]) < math.cos(math.radians(IMPACT_FACE_DEG)):
            mujoco.mj_contactForce(m, d, i, force)
            impact[wheels.index(other)] |= force[0] > limit
    return body, impact


def test_collision_scan_matches_mujoco_contact_forces():
    env = MarsTTAEnv()
    env.reset(seed=0, options={"terrain": boulder(), "start": (3.0, 6.0, 0.0),
                               "goal": (9.0, 6.0)})
    impacts = 0
    for _ in range(60):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.1], np.float32))
        body, impact = reference_scan(env)
        assert env._collisions.body_contact == body
        np.testing.assert_array_equal(env._collisions.impacts, impact)
        impacts += int(impact.any())
        if term or trunc:
            break
    assert impacts > 0  # the scan was checked on impacts, not only on rolling
    assert info["collisions"] >= 1
    env.close()


def test_entrapment_window():
    w = EntrapmentWindow(5)
    for _ in range(4):
        w.push(0.01, 1.0, 1.0)
    assert not w.trapped(0.1, 0.5, 0.8)  # the window is not full yet
    w.push(0.01, 1.0, 1.0)
    assert w.trapped(0.1, 0.5, 0.8)
    w.push(0.2, 1.0, 1.0)  # one real move within the window
    assert not w.trapped(0.1, 0.5, 0.8)
    for _ in range(5):
        w.push(0.0, 1.0, 0.5)  # standing, wheels barely turning: not spinning in place
    assert not w.trapped(0.1, 0.5, 0.8)
    for _ in range(5):
        w.push(0.0, 0.3, 1.0)  # too little throttle
    assert not w.trapped(0.1, 0.5, 0.8)
    w.reset()
    assert not w.trapped(0.1, 0.5, 0.8)
    with pytest.raises(ValueError, match="window"):
        EntrapmentWindow(0)


def _grids(seed: int) -> tuple[GridMap, GridMap]:
    rng = np.random.default_rng(seed)
    elev = rng.normal(0.0, 0.3, (40, 50)).astype(np.float32)
    elev[rng.random(elev.shape) < 0.1] = np.nan  # unseen cells
    cost = rng.random((40, 50)).astype(np.float32)
    seen = GridMap.from_layers(0.1, (-1.0, 2.0), **{ELEVATION: elev, COST: cost})
    truth = GridMap.from_layers(0.05, (-1.2, 1.9), **{
        ELEVATION: rng.normal(0.0, 0.3, (90, 110)).astype(np.float32)})
    return seen, truth


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-3.0, 6.0), y=st.floats(0.0, 8.0), yaw=st.floats(-4.0, 4.0),
       seed=st.integers(0, 3))
def test_map_patch_matches_gridmap_sample(x, y, yaw, seed):
    seen, truth = _grids(seed)
    n, cell = 9, 0.15
    half = (np.arange(n) - (n - 1) / 2.0) * cell
    dy, dx = np.meshgrid(half, half, indexing="ij")
    c, s = math.cos(yaw), math.sin(yaw)
    pts = np.stack([x + c * dx - s * dy, y + s * dx + c * dy], axis=-1)
    ground = truth.sample(ELEVATION, np.array([[x, y]]), fill=0.0)[0]
    elev = np.nan_to_num(seen.sample(ELEVATION, pts, fill=np.nan) - ground, nan=0.0)
    cost = seen.sample(COST, pts, fill=1.0)
    patch = MapPatch(n, cell).cut(seen, x, y, yaw, truth)
    assert patch.dtype == np.float32 and patch.shape == (2, n, n)
    np.testing.assert_allclose(patch[0], elev, atol=1e-6)
    np.testing.assert_array_equal(patch[1], cost)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-3.0, 6.0), y=st.floats(0.0, 8.0), yaw=st.floats(-4.0, 4.0),
       seed=st.integers(0, 3), cell=st.sampled_from([0.25, 0.3, 0.8]))
def test_pooled_patch_is_the_mean_of_the_map_cells_around_each_centre(x, y, yaw, seed, cell):
    """Each cell of a pooled patch is the mean of ``GridMap.sample`` over the k x k map
    cells around the one under its centre, k = round(cell / map resolution), rows and
    columns from k // 2 before it; unseen elevation counts as 0, off-map cost as 1."""
    seen, truth = _grids(seed)
    n, res = 7, seen.resolution
    k = round(cell / res)
    half = (np.arange(n) - (n - 1) / 2.0) * cell
    dy, dx = np.meshgrid(half, half, indexing="ij")
    c, s = math.cos(yaw), math.sin(yaw)
    centres = np.stack([x + c * dx - s * dy, y + s * dx + c * dy], axis=-1)  # (n, n, 2)
    rc = seen.world_to_cell(centres)[..., None, None, :]  # (n, n, 1, 1, 2)
    steps = np.arange(k) - k // 2
    box = rc + np.stack(np.meshgrid(steps, steps, indexing="ij"), axis=-1)  # (n, n, k, k, 2)
    pts = seen.cell_to_world(box)
    ground = truth.sample(ELEVATION, np.array([[x, y]]), fill=0.0)[0]
    elev = np.nan_to_num(seen.sample(ELEVATION, pts, fill=np.nan) - ground, nan=0.0)
    cost = seen.sample(COST, pts, fill=1.0)
    pooled = MapPatch(n, cell, pooled=True).cut(seen, x, y, yaw, truth)
    np.testing.assert_allclose(pooled[0], elev.mean(axis=(2, 3)), atol=1e-5)
    np.testing.assert_allclose(pooled[1], cost.mean(axis=(2, 3)), atol=1e-5)
    # the observation's patches: local_map point-sampled, wide_map pooled
    np.testing.assert_array_equal(MapPatch.observation("wide_map", n, cell).cut(
        seen, x, y, yaw, truth), pooled)
    assert not MapPatch.observation("local_map", n, cell).pooled


def test_pooled_patch_follows_a_new_map():
    """The summed-area tables are the map's: a patch cut from another map reads it."""
    seen, truth = _grids(0)
    other, _ = _grids(1)
    patch = MapPatch(5, 0.4, pooled=True)
    first = patch.cut(seen, 2.0, 4.0, 0.5, truth)
    np.testing.assert_array_equal(patch.cut(other, 2.0, 4.0, 0.5, truth),
                                  MapPatch(5, 0.4, pooled=True).cut(other, 2.0, 4.0, 0.5, truth))
    np.testing.assert_array_equal(patch.cut(seen, 2.0, 4.0, 0.5, truth), first)


def test_layer_values_match_gridmap_sample():
    seen, _ = _grids(0)
    xy = np.random.default_rng(1).uniform([-2.0, 1.0], [5.0, 7.0], (200, 2))
    np.testing.assert_array_equal(layer_values(seen, COST, xy, 1.0),
                                  seen.sample(COST, xy, fill=1.0))
