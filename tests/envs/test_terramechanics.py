"""Wheel-soil model: analytic Bekker/Wong relations, the slip inverse, the soil table."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from marstta.core.classes import NUM_CLASSES, TerrainClass
from marstta.envs import terramechanics as tm

WHEEL = tm.WheelParams()
LOAD = 183.0 * 3.721 / 6.0  # static load of one wheel of the rover on Mars, N


def test_static_sinkage_satisfies_bekker_load_equation():
    sand = tm.MARS_DRIFT_SAND
    k = sand.kc / WHEEL.width_m + sand.k_phi
    d = 2 * WHEEL.radius_m
    loads = np.array([10.0, 113.0, 500.0])
    z = tm.static_sinkage(loads, np.full(3, sand.n), np.full(3, k), d)
    # Bekker: W = (3 - n) k sqrt(D) z^((2n + 1) / 2) / 3
    back = (3 - sand.n) * k * math.sqrt(d) * z ** ((2 * sand.n + 1) / 2) / 3
    np.testing.assert_allclose(back, loads, rtol=1e-10)
    assert np.all(np.diff(z) > 0)


def test_compaction_resistance_is_the_integral_of_pressure():
    n, k, b, z = 1.1, 1.5e6, 0.16, 0.03
    zz = np.linspace(0.0, z, 20001)
    integral = b * np.trapezoid(k * zz ** n, zz)  # work per unit length = b * int p dz
    got = tm.compaction_resistance(np.array([z]), np.array([n]), np.array([k]), b)[0]
    assert got == pytest.approx(integral, rel=1e-6)


def test_thrust_fraction_limits_and_monotone():
    x = np.geomspace(1e-6, 1e4, 500)
    g = tm.thrust_fraction(x)
    assert np.all(np.diff(g) > 0)
    assert g[0] == pytest.approx(x[0] / 2, rel=1e-3)
    assert g[-1] == pytest.approx(1.0 - 1e-4, abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.001, 0.99), st.floats(0.005, 0.2), st.floats(0.002, 0.05))
def test_slip_for_thrust_inverts_janosi_hanamoto(slip, length, k):
    frac = tm.thrust_fraction(np.array([slip * length / k]))
    back = tm.slip_for_thrust(frac, np.array([length]), np.array([k]))
    assert back[0] == pytest.approx(slip, abs=2e-3)


def test_slip_is_one_when_soil_cannot_carry_the_load():
    s = tm.slip_for_thrust(np.array([1.2, 0.999999]), np.array([0.05, 0.05]),
                           np.array([0.02, 0.02]))
    np.testing.assert_array_equal(s, [1.0, 1.0])


def _settle(classes, steps=300, load=LOAD, grade=0.0):
    soil = tm.WheelSoil(len(classes))
    n = len(classes)
    for _ in range(steps):
        soil.update(np.full(n, load), np.asarray(classes), np.full(n, grade),
                    np.ones(n, bool), 0.2)
    return soil


def test_sand_sinks_and_entraps_while_soil_and_rock_stay_firm():
    soil = _settle([TerrainClass.SOIL, TerrainClass.SAND, TerrainClass.BEDROCK,
                    TerrainClass.TRACE])
    z, s = soil.sinkage_m, soil.slip
    assert z[1] > 0.05 and s[1] > 0.99  # dug in at the sinkage cap, spinning
    assert z[1] == pytest.approx(WHEEL.max_sinkage_fraction * WHEEL.radius_m, rel=1e-3)
    assert z[0] < 0.002 and s[0] < 0.05  # firm: under 2 mm, under 5 % slip
    assert z[2] == 0.0 and s[2] == 0.0
    assert z[3] < z[0]


def test_sand_without_slip_sinkage_is_passable():
    table = list(tm.SOIL_TABLE)
    table[TerrainClass.SAND] = dataclasses.replace(tm.MARS_DRIFT_SAND, slip_sinkage_m=0.0)
    soil = tm.WheelSoil(1, table=tuple(table))
    for _ in range(300):
        soil.update(np.array([LOAD]), np.array([TerrainClass.SAND]), np.zeros(1),
                    np.ones(1, bool), 0.2)
    assert 0.003 < soil.sinkage_m[0] < 0.02 and soil.slip[0] < 0.5


def test_uphill_grade_raises_slip_and_a_wheel_at_rest_does_not_slip():
    flat = _settle([TerrainClass.SOIL])
    uphill = _settle([TerrainClass.SOIL], grade=0.2 * LOAD)
    assert uphill.slip[0] > 3 * flat.slip[0]
    rest = tm.WheelSoil(1)
    for _ in range(50):
        rest.update(np.array([LOAD]), np.array([TerrainClass.SAND]), np.zeros(1),
                    np.zeros(1, bool), 0.2)
    assert rest.slip[0] == 0.0


def test_friction_is_mohr_coulomb_shear_over_load():
    soil = _settle([TerrainClass.SOIL, TerrainClass.BEDROCK], steps=50)
    assert soil.friction[1] == pytest.approx(math.tan(math.radians(35.0)))
    assert soil.friction[0] > math.tan(math.radians(tm.MARS_SOIL.friction_deg))  # + cohesion


def test_soil_table_and_validation():
    assert len(tm.SOIL_TABLE) == NUM_CLASSES
    assert tm.SOIL_TABLE[TerrainClass.SAND] is tm.MARS_DRIFT_SAND
    assert all(p.source for p in tm.SOIL_TABLE)
    with pytest.raises(ValueError, match="friction_deg"):
        tm.SoilParams("bad", friction_deg=95.0)
    with pytest.raises(ValueError, match="k_phi"):
        tm.SoilParams("bad", k_phi=-1.0)
    with pytest.raises(ValueError, match="max_sinkage_fraction"):
        tm.WheelParams(max_sinkage_fraction=0.0)
    with pytest.raises(ValueError, match="soil table"):
        tm.WheelSoil(2, table=tm.SOIL_TABLE[:3])
