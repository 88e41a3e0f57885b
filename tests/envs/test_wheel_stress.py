"""The Wong-Reece wheel model against an independent integration (scipy's adaptive
quadrature and root finder), and the behaviour a rigid wheel on soil must show."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from marstta.envs.wheel_stress import wheel_forces

R, B = 0.13, 0.16  # the rover's wheel
LOAD = 113.5  # N: a sixth of 183 kg at Mars gravity
CAP = 0.6 * R
#: (n, kc N/m^(n+1), k_phi N/m^(n+2), c Pa, phi deg, K m, c1, c2)
SOILS = {
    "LETE sand": (0.79, 102e3, 5301e3, 1.3e3, 31.1, 0.012, 0.43, 0.32),
    "dry sand": (1.1, 0.99e3, 1528.43e3, 1.04e3, 28.0, 0.025, 0.18, 0.32),
    "Mars soil": (1.1, 180.2e3, 7130e3, 1.5e3, 30.0, 0.015, 0.43, 0.32),
}


def model(soil, slip, load=LOAD, beta=0.0, n_slip=0.0):
    n, kc, kphi, c, phi, kk, c1, c2 = SOILS[soil]
    return wheel_forces(load, slip, beta, R, B, n, n_slip, kc / B + kphi, c,
                        math.tan(math.radians(phi)), kk, kk, c1, c2, CAP)


def reference(soil, slip, load=LOAD, n_slip=0.0):
    """Straight rolling (no slip angle): sinkage, drawbar pull, torque by quad/brentq."""
    n, kc, kphi, c, phi, kk, c1, c2 = SOILS[soil]
    n += n_slip * max(slip, 0.0)
    k, tan_phi = kc / B + kphi, math.tan(math.radians(phi))

    def parts(t1):
        tm = (c1 + c2 * slip) * t1

        def sigma(th):
            inner = th if th >= tm else t1 - th / tm * (t1 - tm)
            d = math.cos(inner) - math.cos(t1)
            return k * R ** n * d ** n if d > 0 else 0.0

        def tau(th):
            j = R * ((t1 - th) - (1 - slip) * (math.sin(t1) - math.sin(th)))
            return (c + sigma(th) * tan_phi) * (1 - math.exp(-abs(j) / kk)) * np.sign(j)

        def integral(f):
            return quad(f, 0.0, t1, points=[tm], limit=200, epsabs=1e-10)[0]

        fz = R * B * integral(lambda th: sigma(th) * math.cos(th) + tau(th) * math.sin(th))
        fx = R * B * integral(lambda th: tau(th) * math.cos(th) - sigma(th) * math.sin(th))
        return fz, fx, R * R * B * integral(tau)

    t1 = brentq(lambda t: parts(t)[0] - load, 1e-6, math.acos(1 - CAP / R), xtol=1e-12)
    _, fx, tq = parts(t1)
    return R * (1 - math.cos(t1)), fx, tq


@pytest.mark.parametrize("soil", sorted(SOILS))
@pytest.mark.parametrize("slip", [-0.3, 0.0, 0.1, 0.3, 0.6, 0.9])
@pytest.mark.parametrize("n_slip", [0.0, 1.0])
def test_the_model_equals_an_independent_integration(soil, slip, n_slip):
    z, fx, fy, tq = model(soil, slip, n_slip=n_slip)
    if z >= CAP - 1e-9:
        pytest.skip("bottomed out: no load balance to compare")
    z_ref, fx_ref, tq_ref = reference(soil, slip, n_slip=n_slip)
    assert z == pytest.approx(z_ref, rel=0.01)
    assert fx == pytest.approx(fx_ref, abs=0.005 * LOAD)
    assert tq == pytest.approx(tq_ref, rel=0.01, abs=0.005 * LOAD * R)
    assert fy == 0.0


@pytest.mark.parametrize("soil", sorted(SOILS))
def test_drawbar_pull_grows_with_slip_and_rolling_costs_pull(soil):
    slips = np.linspace(0.0, 0.95, 20)
    pull = np.array([model(soil, s)[1] for s in slips])
    assert pull[0] < 0.0  # a free-rolling wheel on soil must be pushed: compaction
    assert (np.diff(pull) > 0.0).all()
    n, kc, kphi, c, phi, *_ = SOILS[soil]
    z = model(soil, 0.95)[0]
    area = B * R * math.acos(1 - z / R)
    assert pull[-1] < c * area + LOAD * math.tan(math.radians(phi))  # Mohr-Coulomb


def test_firm_sand_carries_more_pull_and_sinks_less_than_loose_sand():
    firm, loose = model("LETE sand", 0.3), model("dry sand", 0.3)
    assert firm[1] > loose[1] + 0.05 * LOAD
    assert firm[0] < 0.5 * loose[0]


def test_a_heavier_wheel_sinks_deeper():
    assert model("dry sand", 0.2, load=2 * LOAD)[0] > 1.3 * model("dry sand", 0.2)[0]


def test_a_slipping_wheel_digs_itself_in_and_loses_pull():
    """Slip-sinkage (the exponent grows with slip): on loose sand the sinkage at 60 %
    slip is several times the static one (Ding et al. 2011 measured about 3.5), and
    the pull stops growing: past its peak more slip only digs deeper."""
    slips = np.linspace(0.0, 0.8, 17)  # the sinkage reaches its cap at 0.8
    out = np.array([model("dry sand", s, n_slip=1.0) for s in slips])
    z, pull = out[:, 0], out[:, 1]
    assert (np.diff(z) >= 0.0).all() and z[12] > 3.0 * z[0]  # s = 0.6
    peak = int(np.argmax(pull))
    assert 0 < peak < len(slips) - 1 and pull[-1] < pull[peak] - 0.005 * LOAD
    static = np.array([model("dry sand", s) for s in slips])
    assert (static[1:, 0] < 1.2 * static[0, 0]).all()  # without it, barely any


def test_the_lateral_force_opposes_the_side_slip():
    left = model("LETE sand", 0.2, beta=0.2)
    right = model("LETE sand", 0.2, beta=-0.2)
    assert left[2] < 0.0 < right[2]
    assert left[2] == pytest.approx(-right[2], rel=1e-9)
    assert abs(model("LETE sand", 0.2, beta=0.4)[2]) > abs(left[2])
    # near full shear in both directions they share the Mohr-Coulomb limit
    assert model("LETE sand", 0.5, beta=1.2)[1] < 0.97 * model("LETE sand", 0.5)[1]


def test_no_load_no_force_and_the_sinkage_is_capped():
    assert model("dry sand", 0.3, load=0.0) == (0.0, 0.0, 0.0, 0.0)
    z = model("dry sand", 0.3, load=50 * LOAD)[0]
    assert z == pytest.approx(CAP)
