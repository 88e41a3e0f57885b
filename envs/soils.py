"""Deformable soils of the wheel model (:mod:`marstta.envs.wheel_stress`), from published
measurements: every parameter names its source, and a modelling choice says so.

Work in progress for issue 19 (branch ``issue19-wheel-soil``): not yet used by the env.
Sand comes in three kinds, which a terrain's sand patches will draw from:

* ``firm``: LETE sand (Wong), a dense sand: crossed with little slip;
* ``loose``: the Land Locomotion Lab's dry sand (Bekker, Wong): crossed on the flat with
  slip, trapping on slopes of a few degrees;
* ``drift``: a Martian wind-blown ripple (Zhou et al. 2014) with the friction angle of
  Viking's drift material: a wheel of this rover cannot pull itself across it.

Units: ``kc`` N/m^(n+1), ``k_phi`` N/m^(n+2), ``cohesion_pa`` Pa, ``friction_deg`` degrees,
``shear_modulus_m`` (Janosi-Hanamoto K) m. Values marked [T] were read from a third-party
transcription of the source, not from the source itself (see ``docs/issue19_research.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: The parameter groups a source must cover.
GROUPS = ("pressure-sinkage", "shear strength", "shear modulus", "stress peak",
          "slip-sinkage")


@dataclass(frozen=True)
class Soil:
    """One deformable soil: Bekker's ``n``, ``kc``, ``k_phi``; Mohr-Coulomb
    ``cohesion_pa``, ``friction_deg``; ``shear_modulus_m``; Wong-Reece ``c1``, ``c2``;
    the slip-sinkage ``n_slip``; ``sources`` maps each of :data:`GROUPS` to its source."""

    name: str
    n: float
    kc: float
    k_phi: float
    cohesion_pa: float
    friction_deg: float
    shear_modulus_m: float
    c1: float
    c2: float
    n_slip: float
    sources: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [g for g in GROUPS if not self.sources.get(g)]
        if missing:
            raise ValueError(f"soil {self.name!r} lacks sources for {missing}")
        for name in ("n", "k_phi", "shear_modulus_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 < self.friction_deg < 90.0:
            raise ValueError(f"friction_deg must be in (0, 90), got {self.friction_deg!r}")

    def k(self, width_m: float) -> float:
        """Bekker's modulus ``kc / b + k_phi`` of a wheel ``width_m`` wide (N/m^(n+2))."""
        return self.kc / width_m + self.k_phi

    @property
    def tan_phi(self) -> float:
        return math.tan(math.radians(self.friction_deg))


_SLIP_SINKAGE = ("modelling choice: n_slip makes the sinkage at 60 % slip 3.5 times the "
                 "static one for this rover's wheel (113.5 N, r 0.13 m, b 0.16 m), the "
                 "ratio Ding et al. 2011 (J. Terramechanics 48(1)) measured for a smooth "
                 "wheel [T, digitised]")
_WR_LOOSE = "Wong & Reece 1967, Part I, Table 1, loose sand: c1 0.18, c2 0.32 [T]"
_WR_COMPACT = "Wong & Reece 1967, Part I, Table 1, compact sand: c1 0.43, c2 0.32 [T]"

FIRM_SAND = Soil(
    "firm sand", n=0.79, kc=102e3, k_phi=5301e3, cohesion_pa=1.3e3, friction_deg=31.1,
    shear_modulus_m=0.012, c1=0.43, c2=0.32, n_slip=0.41,
    sources={"pressure-sinkage": "LETE sand, Wong (Theory of Ground Vehicles) [T]",
             "shear strength": "LETE sand, Wong [T]",
             "shear modulus": "LETE sand, Wong: K 1.2 cm [T]",
             "stress peak": _WR_COMPACT, "slip-sinkage": _SLIP_SINKAGE})

LOOSE_SAND = Soil(
    "loose sand", n=1.1, kc=0.99e3, k_phi=1528.43e3, cohesion_pa=1.04e3, friction_deg=28.0,
    shear_modulus_m=0.025, c1=0.18, c2=0.32, n_slip=0.99,
    sources={"pressure-sinkage": "dry sand (LLL), Wong 2008, Table 2.3 [T]",
             "shear strength": "dry sand (LLL), Wong 2008, Table 2.3 [T]",
             "shear modulus": "Wong 2008: K about 2.5 cm for loose sand (recalled, "
                              "not re-read)",
             "stress peak": _WR_LOOSE, "slip-sinkage": _SLIP_SINKAGE})

DRIFT_SAND = Soil(
    "drift sand", n=1.4, kc=5.2e3, k_phi=5019e3, cohesion_pa=0.25e3, friction_deg=18.0,
    shear_modulus_m=0.025, c1=0.18, c2=0.32, n_slip=1.14,
    sources={"pressure-sinkage": "Mars wind-blown ripple, Zhou et al. 2014 (J. Field "
                                 "Robotics 31(1)), Table III, Reece form converted for "
                                 "b = 0.16 m [T]",
             "shear strength": "cohesion: Zhou et al. 2014 ripple [T]; friction: Viking "
                               "drift material, Moore et al. 1982/1987, about 18 deg",
             "shear modulus": "Zhou et al. 2014 ripple: K 2.5 cm [T]",
             "stress peak": _WR_LOOSE, "slip-sinkage": _SLIP_SINKAGE})

MARS_SOIL = Soil(
    "Mars soil", n=1.1, kc=180.2e3, k_phi=7130e3, cohesion_pa=1.5e3, friction_deg=30.0,
    shear_modulus_m=0.015, c1=0.43, c2=0.32, n_slip=0.64,
    sources={"pressure-sinkage": "Mars soil 1 (Opportunity), Zhou et al. 2014, Table III, "
                                 "Reece form converted for b = 0.16 m [T]",
             "shear strength": "cohesion: Zhou et al. 2014 soil 1 [T]; friction: Gale "
                               "plains, Arvidson et al. 2014 [T]",
             "shear modulus": "Zhou et al. 2014 soil 1: K 1.5 cm [T]",
             "stress peak": _WR_COMPACT, "slip-sinkage": _SLIP_SINKAGE})

#: The sand kinds a sand patch draws from.
SAND_KINDS: dict[str, Soil] = {"firm": FIRM_SAND, "loose": LOOSE_SAND, "drift": DRIFT_SAND}
