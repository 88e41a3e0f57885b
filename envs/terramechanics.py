"""Wheel-soil interaction for rigid MuJoCo contacts: Bekker sinkage, Wong's compaction
resistance and Janosi-Hanamoto slip-dependent traction, per terrain class.

MuJoCo's contacts are rigid, so the soil is modelled here and fed back through three
of MuJoCo's own mechanisms, all set once per control step (stable, and cheap):

* **sinkage** shrinks the wheel's collision sphere to ``r - z``: the hub, and with it
  the visual wheel, settles ``z`` into the ground while the contact stays rigid;
* **traction limit**: the wheel's Coulomb friction is set to ``F_max / W`` with the
  Mohr-Coulomb soil thrust ``F_max = A c + W tan(phi)``, so a wheel whose soil
  cannot carry the shear slides in the solver (on slopes, sideways);
* **slip**: the drive servo's target spin is reduced to ``(1 - s)`` of the commanded
  one, ``s`` the Janosi-Hanamoto slip at which the thrust ``F_t(s)`` balances the
  load on the wheel (compaction resistance plus grade). The rover's ground speed
  then follows the slip through the rigid rolling contact.

Equations (Wong, *Theory of Ground Vehicles*, 4th ed., 2008, chapter 2; Bekker 1969):

* rigid-wheel static sinkage (Bekker):
  ``z0 = (3 W / ((3 - n) k sqrt(D)))^(2 / (2n + 1))``, ``k = kc / b + k_phi``;
* slip sinkage: a slipping wheel digs itself in. Balancing the soil it excavates
  (rate proportional to ``s``) with the fresh soil it rolls onto (rate proportional to
  ``1 - s``) gives ``z = z0 + z_dig s / (1 - s)``, capped at ``max_sinkage_fraction r``;
  ``z_dig`` is a per-class model parameter (zero on firm ground), the phenomenon is
  the slip-sinkage measured by Ding et al. (J. Field Robotics 28(2), 2011);
* compaction resistance: ``R_c = b k z^(n+1) / (n + 1)``;
* contact length ``l = r acos(1 - z / r)``, area ``A = b l``;
* thrust (Janosi-Hanamoto, integrated over the contact):
  ``F_t(s) = F_max (1 - K / (s l) (1 - exp(-s l / K)))``.

The soil table (:data:`SOIL_TABLE`) is the one place the class parameters live.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from marstta.core.classes import NUM_CLASSES, TerrainClass
from marstta.core.validation import non_negative, positive, unit_interval


@dataclass(frozen=True)
class SoilParams:
    """Bekker-Wong parameters of one terrain class (SI units).

    ``n`` exponent, ``kc`` N/m^(n+1), ``k_phi`` N/m^(n+2), ``cohesion_pa`` Pa,
    ``friction_deg`` internal friction angle, ``shear_modulus_m`` Janosi-Hanamoto K
    in metres, ``slip_sinkage_m`` the ``z_dig`` of the slip-sinkage law. ``rigid``
    marks rock-like ground: no sinkage, Coulomb grip ``tan(friction_deg)``.
    """

    name: str
    n: float = 1.0
    kc: float = 0.0
    k_phi: float = 1.0
    cohesion_pa: float = 0.0
    friction_deg: float = 30.0
    shear_modulus_m: float = 0.01
    slip_sinkage_m: float = 0.0
    rigid: bool = False
    source: str = ""

    def __post_init__(self) -> None:
        positive("n", self.n)
        non_negative("kc", self.kc)
        positive("k_phi", self.k_phi)
        non_negative("cohesion_pa", self.cohesion_pa)
        phi = positive("friction_deg", self.friction_deg)
        if phi >= 90.0:
            raise ValueError(f"friction_deg must be < 90, got {phi}")
        positive("shear_modulus_m", self.shear_modulus_m)
        non_negative("slip_sinkage_m", self.slip_sinkage_m)


#: MSS-A Mars soil simulant pressure-sinkage values (n, kc, k_phi) as quoted in issue 4,
#: with the cohesion and friction angle of Martian "crusty to cloddy" soil from
#: Moore et al., USGS Prof. Paper 1389 (1987), Table 18 (Viking lander sites).
MARS_SOIL = SoilParams(
    "soil", n=0.63, kc=18.7e3, k_phi=763e3, cohesion_pa=1100.0, friction_deg=30.8,
    shear_modulus_m=0.01,
    source="MSS-A (n, kc, k_phi); Moore et al. 1987 crusty-to-cloddy (c, phi)")

#: Loose aeolian drift: Bekker values of the Land Locomotion Lab's dry sand (Wong 2008,
#: Table 2.3: n = 1.1, kc = 0.99 kN/m^(n+1), k_phi = 1528.43 kN/m^(n+2)), the cohesion
#: and friction of Martian drift material (Moore et al. 1987: c = 1.6 kPa, phi = 18 deg),
#: K = 2.5 cm (loose sand, Wong 2008) and a slip-sinkage depth chosen so that a slipping
#: wheel digs in, as Spirit's did at Troy (2009): the class is a trap, as TTA-GEP says.
MARS_DRIFT_SAND = SoilParams(
    "sand", n=1.1, kc=0.99e3, k_phi=1528.43e3, cohesion_pa=1600.0, friction_deg=18.0,
    shear_modulus_m=0.025, slip_sinkage_m=0.04,
    source="Wong 2008 LLL dry sand (n, kc, k_phi); Moore et al. 1987 drift (c, phi)")

#: Wheel tracks: the same soil, compacted (k_phi doubled, an assumption), no digging.
COMPACTED_SOIL = SoilParams(
    "trace", n=0.63, kc=18.7e3, k_phi=1526e3, cohesion_pa=1100.0, friction_deg=30.8,
    shear_modulus_m=0.008, source="MARS_SOIL with k_phi doubled (assumed)")

#: Bedrock, rocks and ridges: rigid, rock-on-metal grip ~ tan(35 deg) (assumed).
ROCK_GROUND = SoilParams("rock", friction_deg=35.0, rigid=True, source="rigid (assumed)")


def _default_table() -> tuple[SoilParams, ...]:
    table = {
        TerrainClass.SOIL: MARS_SOIL,
        TerrainClass.BEDROCK: ROCK_GROUND,
        TerrainClass.ROCK: ROCK_GROUND,
        TerrainClass.ROVER: MARS_SOIL,  # a label error on the ground: treat as soil
        TerrainClass.SKY: MARS_SOIL,  # likewise
        TerrainClass.RIDGE: ROCK_GROUND,
        TerrainClass.TRACE: COMPACTED_SOIL,
        TerrainClass.SAND: MARS_DRIFT_SAND,
        TerrainClass.HOLE: MARS_SOIL,  # a pit in soil: its geometry is in the heightfield
    }
    return tuple(table[c] for c in TerrainClass)


#: Soil parameters per S5Mars class id: the one table of the project.
SOIL_TABLE: tuple[SoilParams, ...] = _default_table()


@dataclass(frozen=True)
class WheelParams:
    """Wheel and model settings: radius and width (m), lag, caps and floors."""

    radius_m: float = 0.13
    width_m: float = 0.16
    #: time constant of the sinkage and slip states, s (smooths the per-step feedback)
    lag_s: float = 0.6
    #: time constant of the wheel-load filter, s: contact forces sampled once per control
    #: step bounce; the soil responds to the mean load
    load_lag_s: float = 1.0
    #: sinkage cap as a fraction of the wheel radius
    max_sinkage_fraction: float = 0.6
    #: loads below this (N) count as a wheel in the air
    min_load_n: float = 1.0
    #: Coulomb friction bounds handed to MuJoCo
    min_friction: float = 0.05
    max_friction: float = 1.5

    def __post_init__(self) -> None:
        positive("radius_m", self.radius_m)
        positive("width_m", self.width_m)
        positive("lag_s", self.lag_s)
        positive("load_lag_s", self.load_lag_s)
        f = unit_interval("max_sinkage_fraction", self.max_sinkage_fraction)
        if f == 0.0:
            raise ValueError("max_sinkage_fraction must be > 0")
        positive("min_load_n", self.min_load_n)
        lo = positive("min_friction", self.min_friction)
        if positive("max_friction", self.max_friction) < lo:
            raise ValueError("max_friction must be >= min_friction")


def static_sinkage(load: np.ndarray, n: np.ndarray, k: np.ndarray, diameter: float) -> np.ndarray:
    """Bekker rigid-wheel sinkage (m) under ``load`` (N), exponent ``n``, modulus ``k``."""
    w = np.maximum(load, 0.0)
    return (3.0 * w / ((3.0 - n) * k * math.sqrt(diameter))) ** (2.0 / (2.0 * n + 1.0))


def compaction_resistance(z: np.ndarray, n: np.ndarray, k: np.ndarray, width: float) -> np.ndarray:
    """Wong's compaction resistance (N) of a wheel of ``width`` (m) at sinkage ``z`` (m)."""
    return width * k * np.maximum(z, 0.0) ** (n + 1.0) / (n + 1.0)


def contact_length(z: np.ndarray, radius: float) -> np.ndarray:
    """Arc length (m) of the wheel-soil contact at sinkage ``z`` (m)."""
    return radius * np.arccos(np.clip(1.0 - z / radius, -1.0, 1.0))


def thrust_fraction(x: np.ndarray) -> np.ndarray:
    """Janosi-Hanamoto ``F_t / F_max`` as a function of ``x = s l / K`` (>= 0)."""
    x = np.asarray(x, dtype=np.float64)
    safe = np.where(x > 1e-9, x, 1.0)
    return np.where(x > 1e-9, 1.0 - (-np.expm1(-safe)) / safe, 0.5 * x)


#: Tabulated x = s l / K for the inverse of :func:`thrust_fraction` (monotone).
_X_TABLE = np.concatenate([np.linspace(0.0, 2.0, 81), np.geomspace(2.05, 1e4, 200)])
_G_TABLE = thrust_fraction(_X_TABLE)


def slip_for_thrust(fraction: np.ndarray, contact_m: np.ndarray, shear_modulus_m: np.ndarray
                    ) -> np.ndarray:
    """Slip in [0, 1] at which the thrust reaches ``fraction`` of ``F_max``.

    1 where even full slip does not deliver it (the wheel spins in place).
    """
    x_full = contact_m / shear_modulus_m  # x at s = 1
    need = np.clip(fraction, 0.0, None)
    x = np.interp(np.minimum(need, _G_TABLE[-1]), _G_TABLE, _X_TABLE)
    slip = np.where(need >= thrust_fraction(x_full), 1.0, x / np.maximum(x_full, 1e-12))
    return np.clip(slip, 0.0, 1.0)


def _table_arrays(table: tuple[SoilParams, ...], width: float) -> dict[str, np.ndarray]:
    """Per-class parameter arrays, indexed by class id."""
    if len(table) != NUM_CLASSES:
        raise ValueError(f"soil table needs {NUM_CLASSES} entries, got {len(table)}")
    return {
        "n": np.array([p.n for p in table]),
        "k": np.array([p.kc / width + p.k_phi for p in table]),
        "c": np.array([p.cohesion_pa for p in table]),
        "tan_phi": np.array([math.tan(math.radians(p.friction_deg)) for p in table]),
        "K": np.array([p.shear_modulus_m for p in table]),
        "dig": np.array([p.slip_sinkage_m for p in table]),
        "rigid": np.array([p.rigid for p in table]),
    }


@dataclass
class WheelSoil:
    """Per-wheel soil state and its update; arrays have one entry per wheel.

    Attributes
    ----------
    sinkage_m, slip : current (lagged) sinkage (m) and model slip in [0, 1].
    load_n : filtered normal load per wheel, N.
    friction : Coulomb coefficient to hand to MuJoCo per wheel.
    resistance_n : compaction resistance (N) per wheel.
    """

    n_wheels: int
    wheel: WheelParams = field(default_factory=WheelParams)
    table: tuple[SoilParams, ...] = SOIL_TABLE

    def __post_init__(self) -> None:
        if self.n_wheels < 1:
            raise ValueError(f"n_wheels must be >= 1, got {self.n_wheels}")
        self._p = _table_arrays(self.table, self.wheel.width_m)
        self.reset()

    def reset(self) -> None:
        """Forget the soil state (wheels at rest on the surface)."""
        self.sinkage_m = np.zeros(self.n_wheels)
        self.slip = np.zeros(self.n_wheels)
        self.load_n = np.full(self.n_wheels, np.nan)  # filtered load; NaN until the first
        self.friction = np.full(self.n_wheels, 0.8)
        self.resistance_n = np.zeros(self.n_wheels)

    def update(self, load_n: np.ndarray, classes: np.ndarray, grade_n: np.ndarray,
               driving: np.ndarray, dt: float) -> None:
        """Advance the state by ``dt`` seconds.

        Parameters
        ----------
        load_n : (n_wheels,) normal load per wheel, N (low-pass filtered here).
        classes : (n_wheels,) terrain class id under each wheel.
        grade_n : (n_wheels,) gravity force along the wheel's heading to overcome
            (uphill positive), N.
        driving : (n_wheels,) bool, True where the wheel is commanded to turn; a wheel
            at rest neither slips nor digs.
        dt : time step, s.
        """
        p, w = self._p, self.wheel
        cls = np.asarray(classes, dtype=np.int64)
        raw = np.maximum(np.asarray(load_n, dtype=np.float64), 0.0)
        beta = 1.0 - math.exp(-dt / w.load_lag_s)
        self.load_n = np.where(np.isnan(self.load_n), raw, self.load_n + beta * (raw - self.load_n))
        load = self.load_n
        n, k, rigid = p["n"][cls], p["k"][cls], p["rigid"][cls]
        z_cap = w.max_sinkage_fraction * w.radius_m
        z0 = static_sinkage(load, n, k, 2.0 * w.radius_m)
        s = self.slip
        z_target = z0 + p["dig"][cls] * s / np.maximum(1.0 - s, 1e-6)
        z_target = np.where(rigid, 0.0, np.minimum(z_target, z_cap))
        alpha = 1.0 - math.exp(-dt / w.lag_s)
        self.sinkage_m = self.sinkage_m + alpha * (z_target - self.sinkage_m)
        z = self.sinkage_m
        resistance = np.where(rigid, 0.0, compaction_resistance(z, n, k, w.width_m))
        length = np.maximum(contact_length(z, w.radius_m), 1e-3)
        f_max = w.width_m * length * p["c"][cls] + load * p["tan_phi"][cls]
        in_contact = load > w.min_load_n
        moving = np.asarray(driving, dtype=bool) & in_contact
        need = (resistance + np.asarray(grade_n, dtype=np.float64)) / np.maximum(f_max, 1e-9)
        s_target = np.where(rigid | ~moving, 0.0,
                            slip_for_thrust(need, length, p["K"][cls]))
        self.slip = self.slip + alpha * (s_target - self.slip)
        mu = np.where(in_contact, f_max / np.maximum(load, 1e-9), p["tan_phi"][cls])
        self.friction = np.clip(mu, w.min_friction, w.max_friction)
        self.resistance_n = resistance
