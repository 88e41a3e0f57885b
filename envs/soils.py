"""Deformable soils of the wheel model (:mod:`marstta.envs.wheel_stress`), from published
measurements: every parameter names its source, and a modelling choice says so.

Each S5Mars class maps to one ground (:data:`CLASS_GROUND`): a deformable :class:`Soil`
or :class:`RigidGround` (rock-like: MuJoCo's Coulomb contact). Sand comes in three kinds;
each sand patch of a terrain draws one from the terrain's seed (:func:`ground_map`):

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
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from marstta.core.classes import NUM_CLASSES, TerrainClass

from .rover import MARS_GRAVITY

#: The parameter groups a source must cover.
GROUPS = ("pressure-sinkage", "shear strength", "shear modulus", "stress peak",
          "slip-sinkage", "density")


@dataclass(frozen=True, eq=False)
class Soil:
    """One deformable soil: Bekker's ``n``, ``kc``, ``k_phi``; Mohr-Coulomb
    ``cohesion_pa``, ``friction_deg``; ``shear_modulus_m``; Wong-Reece ``c1``, ``c2``;
    the slip-sinkage ``n_slip``; the bulk ``density_kgm3`` (the side wall's bulldozing);
    ``sources`` maps each of :data:`GROUPS` to its source.
    Compared and hashed by identity (each soil is one object, named once)."""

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
    density_kgm3: float
    sources: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [g for g in GROUPS if not self.sources.get(g)]
        if missing:
            raise ValueError(f"soil {self.name!r} lacks sources for {missing}")
        for name in ("n", "k_phi", "shear_modulus_m", "density_kgm3"):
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

    def stress_args(self, width_m: float, gravity_mps2: float = MARS_GRAVITY
                    ) -> tuple[float, ...]:
        """The soil's arguments of :func:`marstta.envs.wheel_stress.wheel_forces` and
        ``build_table`` for a wheel ``width_m`` wide, in their order: ``n``, ``n_slip``,
        ``k``, ``c``, ``tan_phi``, ``kx``, ``ky`` (both the shear modulus), ``c1``, ``c2``,
        ``gamma`` (the weight density under ``gravity_mps2``, N/m^3)."""
        return (self.n, self.n_slip, self.k(width_m), self.cohesion_pa, self.tan_phi,
                self.shear_modulus_m, self.shear_modulus_m, self.c1, self.c2,
                self.density_kgm3 * gravity_mps2)


_SLIP_SINKAGE = ("modelling choice: n_slip makes the sinkage at 60 % slip 3.5 times the "
                 "static one for this rover's wheel (113.5 N, r 0.13 m, b 0.16 m), the "
                 "ratio Ding et al. 2011 (J. Terramechanics 48(1)) measured for a smooth "
                 "wheel [T, digitised]")
_DRY_SAND = ("modelling choice: a dry quartz sand's bulk density, 1.5-1.6 g/cm^3 (loose "
             "to firm)")
_WR_LOOSE = "Wong & Reece 1967, Part I, Table 1, loose sand: c1 0.18, c2 0.32 [T]"
_WR_COMPACT = "Wong & Reece 1967, Part I, Table 1, compact sand: c1 0.43, c2 0.32 [T]"

FIRM_SAND = Soil(
    "firm sand", n=0.79, kc=102e3, k_phi=5301e3, cohesion_pa=1.3e3, friction_deg=31.1,
    shear_modulus_m=0.012, c1=0.43, c2=0.32, n_slip=0.41, density_kgm3=1600.0,
    sources={"pressure-sinkage": "LETE sand, Wong (Theory of Ground Vehicles) [T]",
             "shear strength": "LETE sand, Wong [T]",
             "shear modulus": "LETE sand, Wong: K 1.2 cm [T]",
             "stress peak": _WR_COMPACT, "slip-sinkage": _SLIP_SINKAGE,
             "density": _DRY_SAND})

LOOSE_SAND = Soil(
    "loose sand", n=1.1, kc=0.99e3, k_phi=1528.43e3, cohesion_pa=1.04e3, friction_deg=28.0,
    shear_modulus_m=0.025, c1=0.18, c2=0.32, n_slip=0.99, density_kgm3=1500.0,
    sources={"pressure-sinkage": "dry sand (LLL), Wong 2008, Table 2.3 [T]",
             "shear strength": "dry sand (LLL), Wong 2008, Table 2.3 [T]",
             "shear modulus": "Wong 2008: K about 2.5 cm for loose sand (recalled, "
                              "not re-read)",
             "stress peak": _WR_LOOSE, "slip-sinkage": _SLIP_SINKAGE,
             "density": _DRY_SAND})

DRIFT_SAND = Soil(
    "drift sand", n=1.4, kc=5.2e3, k_phi=5019e3, cohesion_pa=0.25e3, friction_deg=18.0,
    shear_modulus_m=0.025, c1=0.18, c2=0.32, n_slip=1.14, density_kgm3=1150.0,
    sources={"pressure-sinkage": "Mars wind-blown ripple, Zhou et al. 2014 (J. Field "
                                 "Robotics 31(1)), Table III, Reece form converted for "
                                 "b = 0.16 m [T]",
             "shear strength": "cohesion: Zhou et al. 2014 ripple [T]; friction: Viking "
                               "drift material, Moore et al. 1982/1987, about 18 deg",
             "shear modulus": "Zhou et al. 2014 ripple: K 2.5 cm [T]",
             "stress peak": _WR_LOOSE, "slip-sinkage": _SLIP_SINKAGE,
             "density": "Viking drift material, Moore et al. 1987 (USGS PP 1389): bulk "
                        "density 1.0-1.3 g/cm^3, the middle (recalled, not re-read)"})

MARS_SOIL = Soil(
    "Mars soil", n=1.1, kc=300.3e3, k_phi=7130e3, cohesion_pa=2.5e3, friction_deg=30.0,
    shear_modulus_m=0.012, c1=0.43, c2=0.32, n_slip=0.64, density_kgm3=1400.0,
    sources={"pressure-sinkage": "Mars soil 3, Zhou et al. 2014 (J. Field Robotics 31(1)), "
                                 "Table III, Reece form converted for b = 0.16 m [T]",
             "shear strength": "cohesion: Zhou et al. 2014 soil 3 [T]; friction: Gale "
                               "plains, Arvidson et al. 2014 [T]",
             "shear modulus": "Zhou et al. 2014 soil 3: K 1.2 cm [T]",
             "stress peak": _WR_COMPACT, "slip-sinkage": _SLIP_SINKAGE,
             "density": "Viking crusty to cloddy material, Moore et al. 1987 (USGS PP "
                        "1389): 1.1-1.6 g/cm^3, 1.4 (recalled, not re-read)"})

#: Wheel tracks: Mars soil compacted by an earlier pass.
COMPACTED_SOIL = Soil(
    "compacted soil", n=MARS_SOIL.n, kc=MARS_SOIL.kc, k_phi=2.0 * MARS_SOIL.k_phi,
    cohesion_pa=MARS_SOIL.cohesion_pa, friction_deg=MARS_SOIL.friction_deg,
    shear_modulus_m=MARS_SOIL.shear_modulus_m, c1=MARS_SOIL.c1, c2=MARS_SOIL.c2,
    n_slip=MARS_SOIL.n_slip, density_kgm3=MARS_SOIL.density_kgm3,
    sources={**MARS_SOIL.sources,
             "pressure-sinkage": "modelling choice: Mars soil with k_phi doubled "
                                 "(a wheel's pass compacts it)"})


@dataclass(frozen=True)
class RigidGround:
    """Rock-like ground: no sinkage, Coulomb grip ``tan(friction_deg)``."""

    name: str
    friction_deg: float
    source: str

    @property
    def tan_phi(self) -> float:
        return math.tan(math.radians(self.friction_deg))


#: Bedrock, rocks and ridges.
ROCK = RigidGround("rock", 35.0, "modelling choice: rock-on-metal grip tan(35 deg)")

#: The sand kinds a sand patch draws from, and their default probabilities (a modelling
#: choice: most sand slows the rover, some traps it; a terrain's generation parameters
#: may weight them otherwise, ``TerrainParams.sand_kind_weights``).
SAND_KINDS: dict[str, Soil] = {"firm": FIRM_SAND, "loose": LOOSE_SAND, "drift": DRIFT_SAND}
SAND_KIND_WEIGHTS: dict[str, float] = {"firm": 0.3, "loose": 0.4, "drift": 0.3}

#: The sand kinds that entrap this rover on the flat: ``scripts/bench_soil.py`` drives it
#: over flat strips of each kind (docs/benchmarks.md, section soil): drift sand entraps it
#: within a metre of a 2, 4 or 8 m strip, firm and loose sand are crossed.
ENTRAPPING_SAND_KINDS = ("drift",)

#: Every ground of the wheel model, indexed by ground id (the values of
#: :func:`ground_map`): Mars soil, compacted soil, rock, then the sand kinds.
GROUNDS: tuple[Soil | RigidGround, ...] = (MARS_SOIL, COMPACTED_SOIL, ROCK,
                                          *SAND_KINDS.values())
#: Ground id of each sand kind.
SAND_GROUND_ID: dict[str, int] = {kind: GROUNDS.index(soil)
                                  for kind, soil in SAND_KINDS.items()}
#: Ground ids of :data:`ENTRAPPING_SAND_KINDS`.
ENTRAPPING_GROUND_IDS: tuple[int, ...] = tuple(SAND_GROUND_ID[k] for k in ENTRAPPING_SAND_KINDS)


def _class_ground() -> np.ndarray:
    ground = {
        TerrainClass.SOIL: MARS_SOIL,
        TerrainClass.BEDROCK: ROCK,
        TerrainClass.ROCK: ROCK,
        TerrainClass.ROVER: MARS_SOIL,  # a label error on the ground: treat as soil
        TerrainClass.SKY: MARS_SOIL,  # likewise
        TerrainClass.RIDGE: ROCK,
        TerrainClass.TRACE: COMPACTED_SOIL,
        TerrainClass.SAND: SAND_KINDS["loose"],  # replaced per patch by ground_map
        TerrainClass.HOLE: MARS_SOIL,  # a pit in soil: its geometry is in the heightfield
    }
    table = np.array([GROUNDS.index(ground[c]) for c in TerrainClass], dtype=np.uint8)
    assert len(table) == NUM_CLASSES
    return table


#: Ground id of each S5Mars class id (sand: see :func:`ground_map`).
CLASS_GROUND: np.ndarray = _class_ground()

#: Stream of the terrain seed that draws the sand kinds (apart from the generator's).
SAND_KIND_STREAM = 0x5A4D


#: Terrain metadata key that sets the sand kinds instead of the seed's draw: one kind
#: name for every patch, or a list with one per patch in :func:`sand_patches` order.
SAND_KINDS_KEY = "sand_patch_kinds"


def sand_patches(labels: np.ndarray, seed: int | None, kinds: str | list[str] | None = None,
                 weights: Sequence[float] | None = None) -> tuple[np.ndarray, list[str]]:
    """The sand patches of a class map and the kind of each.

    A patch is a 4-connected region of sand cells, numbered in raster order of its first
    cell. Returns the (rows, cols) int32 patch index (0 off sand, patch ``i`` is
    ``i + 1``) and each patch's kind: ``kinds`` when given (one name for all, or one per
    patch), else drawn from ``default_rng([seed, SAND_KIND_STREAM])`` (seed None: 0)
    with ``weights`` (one per kind of :data:`SAND_KINDS`, in its order; default
    :data:`SAND_KIND_WEIGHTS`)."""
    patch, count = ndimage.label(np.asarray(labels) == TerrainClass.SAND)
    if kinds is not None:
        names = [kinds] * count if isinstance(kinds, str) else list(kinds)
        bad = sorted(set(names) - set(SAND_KINDS))
        if len(names) != count or bad:
            raise ValueError(f"sand kinds must be one of {sorted(SAND_KINDS)} for each of "
                             f"the {count} patches, got {kinds!r}")
        return patch.astype(np.int32), names
    names = list(SAND_KINDS)
    w = check_sand_weights(SAND_KIND_WEIGHTS.values() if weights is None else weights)
    rng = np.random.default_rng([0 if seed is None else int(seed), SAND_KIND_STREAM])
    drawn = rng.choice(len(names), size=count, p=w / w.sum())
    return patch.astype(np.int32), [names[k] for k in drawn]


def check_sand_weights(weights: Iterable[float]) -> np.ndarray:
    """``weights`` as a float array, one non-negative weight per sand kind (some > 0)."""
    w = np.asarray(list(weights), dtype=np.float64)
    if w.shape != (len(SAND_KINDS),) or not np.all(np.isfinite(w)) or np.any(w < 0) \
            or w.sum() <= 0:
        raise ValueError(f"sand kind weights must be {len(SAND_KINDS)} non-negative numbers "
                         f"(for {list(SAND_KINDS)}) with a positive sum, got {weights!r}")
    return w


def ground_map(labels: np.ndarray, seed: int | None, kinds: str | list[str] | None = None,
               weights: Sequence[float] | None = None) -> np.ndarray:
    """Ground id (index of :data:`GROUNDS`) of every cell of a class map: uint8 (rows,
    cols); each sand patch gets its kind from :func:`sand_patches`."""
    labels = np.asarray(labels)
    ground = CLASS_GROUND[labels]
    patch, names = sand_patches(labels, seed, kinds, weights)
    if names:
        per_patch = np.array([0] + [SAND_GROUND_ID[k] for k in names], dtype=np.uint8)
        sand = patch > 0
        ground[sand] = per_patch[patch[sand]]
    return ground


def sand_summary(labels: np.ndarray, seed: int | None, kinds: str | list[str] | None = None,
                 weights: Sequence[float] | None = None) -> dict[str, dict[str, float]]:
    """Per sand kind: the number of patches and their share of the map's cells (JSON,
    for a terrain's metadata)."""
    patch, names = sand_patches(labels, seed, kinds, weights)
    cells = np.bincount(patch.ravel(), minlength=len(names) + 1)[1:]
    out = {}
    for kind in SAND_KIND_WEIGHTS:
        mine = [i for i, k in enumerate(names) if k == kind]
        out[kind] = {"patches": len(mine), "fraction": float(cells[mine].sum()) / patch.size}
    return out
