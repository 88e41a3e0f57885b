"""The wheel-soil coupling: which contact each wheel gets, the braked skid, the forces'
directions and their absence for a lifted wheel, and bad parameters."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from marstta.envs import terramechanics as tm
from marstta.envs.mars_env import MarsTTAEnv
from marstta.envs.rover import WHEELS
from marstta.envs.soil_trials import pull_ratio, trial_terrain
from marstta.envs.soils import GROUNDS, MARS_SOIL, ROCK, SAND_GROUND_ID


@pytest.fixture(scope="module")
def env():
    e = MarsTTAEnv(terrain_size_m=30.0)
    e.reset(seed=0, options={"terrain": trial_terrain("soil"), "start": (4.0, 15.0, 0.0),
                             "goal": (20.0, 15.0)})
    yield e
    e.close()


def test_each_wheel_gets_the_contact_of_its_ground(env):
    soil, m = env._soil, env.model
    geoms = [m.geom(f"wheel_{w}").id for w in WHEELS]
    rock, drift = GROUNDS.index(ROCK), SAND_GROUND_ID["drift"]
    ground = np.array([0, rock, drift, 0, rock, drift])
    soil.set_ground(ground, np.array([2.0, 2.0, 2.0, 0.0, 0.0, 0.0]))
    assert list(soil._mode) == [tm.SOFT, tm.RIGID, tm.SOFT, tm.BRAKED, tm.RIGID, tm.BRAKED]
    # driven on soil: frictionless, the soil model carries the tangential forces
    assert list(m.geom_condim[geoms]) == [1, 3, 1, 3, 3, 3]
    assert m.geom_friction[geoms[1], 0] == pytest.approx(ROCK.tan_phi)
    # braked on soil: the skid of the soil at its static load
    load = env._static_load
    assert m.geom_friction[geoms[3], 0] == pytest.approx(
        -pull_ratio(MARS_SOIL, env._wheel, load, -1.0), rel=0.02)
    assert m.geom_friction[geoms[5], 0] < m.geom_friction[geoms[3], 0]  # drift: weaker


def test_forces_push_forward_and_resist_the_spin_and_a_lifted_wheel_feels_none(env):
    m, d, soil = env.model, env.data, env._soil
    env.reset(seed=0, options={"terrain": trial_terrain("soil"), "start": (4.0, 15.0, 0.0),
                               "goal": (20.0, 15.0)})
    spin = np.full(len(WHEELS), 2.0)
    soil.set_ground(np.zeros(len(WHEELS), int), spin)
    d.ctrl[env._drive] = spin
    for _ in range(5):
        mujoco.mj_step1(m, d)
        soil.apply(d)
        mujoco.mj_step2(m, d)
    bodies = [m.body(f"wheel_{w}").id for w in WHEELS]
    force, torque = d.xfrc_applied[bodies, :3], d.xfrc_applied[bodies, 3:]
    assert np.all(force[:, 0] > 0.0)  # spinning faster than it moves: thrust ahead
    assert np.all(torque[:, 1] < 0.0)  # the soil resists the spin about the axle (+y)
    assert np.all(soil.slip > 0.0) and np.all(soil.torque_nm > 0.0)
    # a wheel without load gets no soil force
    soil._load[0] = 0.0
    d.sensordata[soil._ids[0, tm._TOUCH]] = 0.0
    soil.apply(d)
    assert np.all(d.xfrc_applied[bodies[0]] == 0.0)
    soil.clear(d)
    assert np.all(d.xfrc_applied[bodies] == 0.0)


def test_sinkage_shrinks_the_collision_sphere(env):
    env.reset(seed=0, options={"terrain": trial_terrain("drift"), "start": (4.0, 15.0, 0.0),
                               "goal": (20.0, 15.0)})
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
    radius = env.model.geom_size[[env.model.geom(f"wheel_{w}").id for w in WHEELS], 0]
    np.testing.assert_allclose(radius, env.rover.wheel_radius_m - info["sinkage_per_wheel"])
    assert info["sinkage"] > 0.02
    assert np.all(info["wheel_grounds"] == SAND_GROUND_ID["drift"])


def test_bad_wheel_parameters_are_refused():
    with pytest.raises(ValueError, match="max_sinkage_fraction"):
        tm.WheelParams(max_sinkage_fraction=0.0)
    for name in ("slip_floor_mps", "hold_speed_mps", "relaxation_m", "load_lag_s"):
        with pytest.raises(ValueError, match=name):
            tm.WheelParams(**{name: -1.0})
    assert tm.WheelParams().max_sinkage_m == pytest.approx(0.6 * 0.13)
