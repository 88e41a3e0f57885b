"""The soils: sourced, and the sand kinds behave as their names say under the wheel model
(a wheel of this rover at its static load; drawbar pull against grade)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marstta.envs.soils import GROUPS, MARS_SOIL, SAND_KINDS, Soil
from marstta.envs.wheel_stress import wheel_forces

R, B, LOAD = 0.13, 0.16, 113.5


def pull_coefficient(soil: Soil, slip: float) -> float:
    _, fx, _, _ = wheel_forces(LOAD, slip, 0.0, R, B, soil.n, soil.n_slip, soil.k(B),
                               soil.cohesion_pa, soil.tan_phi, soil.shear_modulus_m,
                               soil.shear_modulus_m, soil.c1, soil.c2, 0.6 * R)
    return fx / LOAD


def slip_to_roll(soil: Soil) -> float:
    """The slip at which the pull first covers rolling on the flat (nan: never)."""
    slips = np.linspace(0.0, 0.95, 96)
    pull = np.array([pull_coefficient(soil, s) for s in slips])
    ok = np.flatnonzero(pull >= 0.0)
    return float(slips[ok[0]]) if len(ok) else math.nan


def test_every_soil_names_a_source_for_every_parameter_group():
    for soil in (*SAND_KINDS.values(), MARS_SOIL):
        assert set(GROUPS) <= set(soil.sources)
        assert "modelling choice" in soil.sources["slip-sinkage"]


def test_firm_sand_is_crossed_with_little_slip_loose_with_more_drift_traps():
    firm, loose = slip_to_roll(SAND_KINDS["firm"]), slip_to_roll(SAND_KINDS["loose"])
    assert firm < 0.2 < loose < 0.4
    assert math.isnan(slip_to_roll(SAND_KINDS["drift"]))  # never rolls: entrapment


def test_the_climbable_grade_orders_the_soils():
    """The best pull over slip bounds the grade a wheel can climb (tan alpha)."""
    best = {name: max(pull_coefficient(s, x) for x in np.linspace(0, 0.9, 19))
            for name, s in {**SAND_KINDS, "Mars soil": MARS_SOIL}.items()}
    assert best["firm"] > best["Mars soil"] > best["loose"] > 0.0 > best["drift"]
    assert math.degrees(math.atan(best["loose"])) < 10.0  # sand on a slope traps


def test_a_soil_without_sources_is_refused():
    with pytest.raises(ValueError, match="sources"):
        Soil("x", n=1, kc=0, k_phi=1e6, cohesion_pa=0, friction_deg=30,
             shear_modulus_m=0.01, c1=0.4, c2=0.3, n_slip=0, sources={})
