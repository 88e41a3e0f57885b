"""The soil model in MuJoCo: slip, sinkage and entrapment follow from the wheel-soil
forces, and agree with the model's own quasi-static balance (issue 19's validation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marstta.envs.mars_env import MarsTTAEnv
from marstta.envs.soil_trials import (
    climb_limit_deg,
    climbable_slope_deg,
    drive_straight,
    side_slope_drift,
    steady_slip,
    trial_terrain,
    turn_radius_m,
)
from marstta.envs.soils import FIRM_SAND, GROUNDS, MARS_SOIL, SAND_KINDS
from marstta.envs.terramechanics import WheelParams, soil_table
from marstta.envs.wheel_stress import (
    TABLE_SLIP_ANGLES,
    TABLE_SLIPS,
    table_entry_angles,
    table_forces,
    wheel_forces,
)


@pytest.fixture(scope="module")
def env():
    e = MarsTTAEnv(terrain_size_m=30.0)
    yield e
    e.close()


@pytest.fixture(scope="module")
def load(env):
    env.reset(seed=0, options={"terrain": trial_terrain("soil"), "start": (4.0, 15.0, 0.0),
                               "goal": (20.0, 15.0)})
    return env._static_load


def test_the_table_reproduces_the_direct_model():
    wheel = WheelParams()
    theta1 = table_entry_angles(wheel.radius_m, wheel.max_sinkage_m)
    rng = np.random.default_rng(1)
    for soil in (MARS_SOIL, *SAND_KINDS.values()):
        table = soil_table(soil, wheel)
        for _ in range(40):
            w, s, b = rng.uniform(20, 300), rng.uniform(-1, 1), rng.uniform(-0.8, 0.8)
            ref = wheel_forces(w, s, b, wheel.radius_m, wheel.width_m,
                               *soil.stress_args(wheel.width_m), wheel.max_sinkage_m)
            got = table_forces(table, theta1, TABLE_SLIPS, TABLE_SLIP_ANGLES,
                               wheel.radius_m, w, s, b)
            assert got[0] == pytest.approx(ref[0], rel=0.02, abs=2e-4)
            np.testing.assert_allclose(got[1:4], ref[1:], atol=0.01 * w)


@pytest.mark.parametrize("soil, ground", [(MARS_SOIL, "soil"), (FIRM_SAND, "firm")])
def test_climbable_slope_matches_the_quasi_static_balance(env, load, soil, ground):
    predicted = climbable_slope_deg(soil, env._wheel, load)
    measured = climb_limit_deg(env, ground, lo=predicted - 6.0, hi=predicted + 6.0)
    assert measured == pytest.approx(predicted, abs=2.0)


def test_slip_on_soil_rises_with_the_slope_as_the_model_says(env, load):
    slips = []
    for slope in (0.0, 5.0, 10.0):
        trial = drive_straight(env, trial_terrain("soil", slope))
        assert trial.climbs
        assert trial.slip == pytest.approx(steady_slip(MARS_SOIL, env._wheel, load, slope),
                                           abs=0.08)
        slips.append(trial.slip)
    assert slips[0] < slips[1] < slips[2]
    # at the GEP slope threshold (Table 3: 10 deg) the rover climbs with moderate slip
    assert slips[2] < 0.45


@pytest.mark.parametrize("width", [2.0, 4.0, 8.0])
def test_firm_sand_is_crossed_and_drift_sand_entraps_whatever_the_strip_width(env, width):
    strip = (7.0, 7.0 + width)
    goal = strip[1] + 3.0
    firm = drive_straight(env, trial_terrain("firm", strip=strip), 80.0, goal_x=goal)
    drift = drive_straight(env, trial_terrain("drift", strip=strip), 80.0, goal_x=goal)
    assert firm.outcome == "success"
    assert drift.outcome == "entrapped"
    assert drift.max_sinkage_m > 0.04 > firm.max_sinkage_m
    assert 7.0 < 4.0 + drift.advance_m < 7.0 + width  # stuck inside the strip


def test_loose_sand_slows_on_the_flat_and_traps_on_a_slope(env):
    flat = drive_straight(env, trial_terrain("loose"))
    assert flat.climbs and 0.1 < flat.slip < 0.5
    steep = drive_straight(env, trial_terrain("loose", 8.0))
    assert steep.outcome == "entrapped"


def test_a_trapped_rover_spins_its_wheels_and_sinks(env):
    trial = drive_straight(env, trial_terrain("drift"))
    assert trial.outcome == "entrapped"
    assert trial.spin_ratio > 0.9  # the wheels turn at the commanded rate
    assert trial.slip > 0.9
    assert trial.max_sinkage_m > 0.05


def test_backing_out_works_downhill_and_not_from_drift_sand(env):
    """Reversing down a loose-sand slope the rover could not climb adds the grade to the
    pull; in drift sand on the flat there is no pull in either direction."""
    up = drive_straight(env, trial_terrain("loose", 8.0), start_x=10.0)
    assert up.outcome == "entrapped"
    down = drive_straight(env, trial_terrain("loose", 8.0), start_x=10.0, throttle=-1.0,
                          seconds=15.0)
    assert down.advance_m < -1.0
    stuck = drive_straight(env, trial_terrain("drift"), start_x=10.0, throttle=-1.0,
                           seconds=15.0)
    assert stuck.outcome == "entrapped" and abs(stuck.advance_m) < 0.3


def test_each_ground_has_its_contact():
    assert [g.name for g in GROUNDS][:3] == ["Mars soil", "compacted soil", "rock"]
    assert math.isclose(GROUNDS[2].tan_phi, math.tan(math.radians(35.0)))


def test_on_soft_ground_the_rover_understeers_and_crabs_downhill_but_not_on_rock(env):
    r_min = env.rover.min_turn_radius_m
    assert turn_radius_m(env, "bedrock") == pytest.approx(r_min, rel=0.03)
    soft = turn_radius_m(env, "soil")
    assert r_min * 1.03 < soft < r_min * 1.3  # lateral shear needs slip angles
    assert abs(side_slope_drift(env, "bedrock", 10.0)) < 0.03
    drift5, drift10 = side_slope_drift(env, "soil", 5.0), side_slope_drift(env, "soil", 10.0)
    assert 0.0 < drift5 < drift10 < 0.3
