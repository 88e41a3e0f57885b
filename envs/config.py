"""Every setting of ``MarsTTA-v0``: :class:`MarsTTAConfig` and its :class:`RewardWeights`."""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.core.validation import finite, integer_at_least, non_negative, positive
from marstta.tta.classifier import CLASSIFIER_MODES

from .perception import PERCEPTIONS
from .tasks import HAZARD_MIN_TRAP_M, TASK_FAMILIES
from .terrain import check_difficulty


@dataclass(frozen=True)
class RewardWeights:
    """Reward terms (see :class:`MarsTTAEnv`)."""

    progress_per_m: float = 1.0
    time_per_s: float = 0.05
    collision: float = 1.0
    rollover: float = 10.0
    entrapment: float = 10.0
    success: float = 10.0

    def __post_init__(self) -> None:
        for f in fields(self):
            non_negative(f.name, getattr(self, f.name))


@dataclass(frozen=True)
class MarsTTAConfig:
    """Every setting of the environment, with its default (SI units, ``_deg`` degrees)."""

    #: procedural terrain: side (m), grid resolution (m), preset
    terrain_size_m: float = 40.0
    terrain_resolution_m: float = 0.05
    difficulty: str = "medium"  # a preset of marstta.envs.terrain.DIFFICULTIES
    #: draw a new terrain on every reset (else keep the current one)
    new_terrain_each_reset: bool = True
    #: terrain pool: 0 draws every generated terrain afresh (seed from the env's RNG); K > 0
    #: draws it from K fixed terrains, seeds ``terrain_pool_seed + k`` (the default,
    #: 2**31, lies outside the fresh draws' [0, 2**31 - 1), so held-out evaluation on fresh
    #: terrains never meets a training one), each built once and kept in memory
    terrain_pool: int = 0
    terrain_pool_seed: int = 2**31
    #: physics: heightfield resolution (m), step (s), control period (s)
    physics_resolution_m: float = 0.05
    timestep_s: float = 0.02
    control_dt_s: float = 0.2
    settle_s: float = 1.0
    #: the rover: dimensions (checked against the MJCF), R_mr and top speed
    rover: RoverSpec = field(default_factory=RoverSpec)
    #: task: start-goal distance range (m), goal radius (m), keep-out from the map edge (m)
    goal_distance_min_m: float = 8.0
    goal_distance_max_m: float = 15.0
    goal_tolerance_m: float = 0.5
    edge_margin_m: float = 2.0
    clearance_m: float = 1.0  # > the footprint half-diagonal (0.9 m): a start the rover fits
    #: start and goal are joined by ground this clear of impassable cells (half a width+)
    corridor_clearance_m: float = 0.6
    #: task family (marstta.envs.tasks.TASK_FAMILIES): "any" (start and goal
    #: ``goal_distance_*`` apart), "crossing" (``crossing_distance_m`` apart, the straight
    #: segment over ``crossing_min_sand_m`` of sand or impassable ground) or "hazard" (as
    #: far apart, the start facing the goal, the segment over ``hazard_min_trap_m`` of
    #: drift sand under all the wheels, which entraps the rover); for both, a reference
    #: plan with the navigator's margins reaching the goal from the start and the poses
    #: around it
    task_family: str = "any"
    crossing_distance_m: tuple[float, float] = (15.0, 30.0)
    crossing_min_sand_m: float = 2.0
    hazard_min_trap_m: float = HAZARD_MIN_TRAP_M
    #: termination limits
    roll_limit_deg: float = 30.0
    pitch_limit_deg: float = 30.0
    entrapment_window_s: float = 10.0
    entrapment_progress_m: float = 0.1
    entrapment_min_throttle: float = 0.5
    entrapment_min_spin: float = 0.8
    #: a wheel impact: a push on a steep face above this multiple of the static wheel load
    impact_load_factor: float = 1.0
    #: contacts of one source closer in time than this (s) are one collision
    collision_debounce_s: float = 1.0
    #: egocentric map patch: cells per side, cell size (m); cost map resolution (m)
    map_patch_cells: int = 32
    map_patch_resolution_m: float = 0.15
    #: a second, coarse egocentric patch (observation key ``wide_map``) to see detours
    #: beyond ``local_map``: cells per side (0: none) and cell size (m), each cell the mean
    #: of the map cells round its centre; 32 cells of 0.8 m reach 12.8 m on each side
    wide_map_cells: int = 0
    wide_map_resolution_m: float = 0.8
    cost_map_resolution_m: float = 0.1
    #: what the observation's map patch (and planning agents) see: "ground_truth" (the
    #: privileged terrain) or "navcam" (the map built from Navcam stereo pairs, one pair
    #: every ``navcam_map_every`` control steps at ``navcam_map_px`` pixels)
    perception: str = "ground_truth"
    navcam_map_every: int = 5
    navcam_map_px: int = 512
    #: stereo points farther than this (m) are not mapped: depth error grows as range^2
    navcam_range_m: float = 7.0
    #: labels of the Navcam map (marstta.tta.CLASSIFIER_MODES): "oracle" (each point
    #: labelled by the terrain under it), "learned" (the segmentation network on each
    #: left image; needs torch), "none" (geometry only); ``classifier_weights`` a
    #: ``.pt`` file for "learned" (None: the shipped network)
    classifier: str = "oracle"
    classifier_weights: str | None = None
    #: Navcam images in the observation, and their size (pixels)
    navcam_images: bool = False
    navcam_width: int = 256
    navcam_height: int = 256
    #: size of rgb_array / depth_array frames
    render_width: int = 640
    render_height: int = 480
    reward: RewardWeights = field(default_factory=RewardWeights)

    @property
    def map_patches(self) -> dict[str, tuple[int, float]]:
        """The observation's map patches: key -> (cells per side, cell size m)."""
        out = {"local_map": (self.map_patch_cells, self.map_patch_resolution_m)}
        if self.wide_map_cells:
            out["wide_map"] = (self.wide_map_cells, self.wide_map_resolution_m)
        return out

    @classmethod
    def with_overrides(cls, base: MarsTTAConfig | None = None, **overrides: Any) -> MarsTTAConfig:
        """``base`` (default: the defaults) with ``overrides``; an unknown name or a bad
        value raises ``ValueError``. ``rover`` and ``reward`` may be given as dicts of
        their fields (as JSON command lines do), which override the base's."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise ValueError(f"unknown MarsTTAEnv arguments {unknown}; valid are {sorted(names)}")
        if base is not None and not isinstance(base, cls):
            raise ValueError(f"config must be a {cls.__name__}, got {type(base).__name__}")
        base = cls() if base is None else base
        for name in ("rover", "reward"):
            value = overrides.get(name)
            if isinstance(value, dict):
                inner = getattr(base, name)
                valid = {f.name for f in fields(inner)}
                if set(value) - valid:
                    raise ValueError(f"unknown {name} fields {sorted(set(value) - valid, key=str)}"
                                     f"; valid are {sorted(valid)}")
                overrides[name] = replace(inner, **value)
        return replace(base, **overrides)

    def __post_init__(self) -> None:
        for name in ("terrain_size_m", "terrain_resolution_m", "physics_resolution_m",
                     "timestep_s", "control_dt_s", "goal_distance_min_m", "goal_distance_max_m",
                     "goal_tolerance_m", "roll_limit_deg", "pitch_limit_deg",
                     "entrapment_window_s", "entrapment_progress_m", "impact_load_factor",
                     "collision_debounce_s", "navcam_range_m",
                     "map_patch_resolution_m", "wide_map_resolution_m",
                     "cost_map_resolution_m"):
            positive(name, getattr(self, name))
        for name in ("settle_s", "edge_margin_m", "clearance_m", "corridor_clearance_m",
                     "entrapment_min_throttle", "entrapment_min_spin"):
            non_negative(name, getattr(self, name))
        for name in ("new_terrain_each_reset", "navcam_images"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.goal_distance_max_m < self.goal_distance_min_m:
            raise ValueError("goal_distance_max_m must be >= goal_distance_min_m")
        check_difficulty(self.difficulty)
        if self.task_family not in TASK_FAMILIES:
            raise ValueError(f"task_family must be one of {TASK_FAMILIES}, "
                             f"got {self.task_family!r}")
        pair = self.crossing_distance_m
        if not isinstance(pair, tuple | list) or len(pair) != 2 or not (
                0.0 < finite("crossing_distance_m", pair[0])
                <= finite("crossing_distance_m", pair[1])):
            raise ValueError(f"crossing_distance_m must be (min, max) with 0 < min <= max, "
                             f"got {pair!r}")
        object.__setattr__(self, "crossing_distance_m", (float(pair[0]), float(pair[1])))
        positive("crossing_min_sand_m", self.crossing_min_sand_m)
        positive("hazard_min_trap_m", self.hazard_min_trap_m)
        if self.control_dt_s < self.timestep_s:
            raise ValueError("control_dt_s must be at least one timestep_s")
        if self.perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {PERCEPTIONS}, got {self.perception!r}")
        if self.classifier not in CLASSIFIER_MODES:
            raise ValueError(f"classifier must be one of {CLASSIFIER_MODES}, "
                             f"got {self.classifier!r}")
        if self.perception != "navcam" and self.classifier != "oracle":
            raise ValueError(f"classifier={self.classifier!r} labels the Navcam map: it needs "
                             f"perception='navcam' (the ground-truth map has the true labels)")
        if self.classifier_weights is not None and self.classifier != "learned":
            raise ValueError("classifier_weights is only used with classifier='learned'")
        if not isinstance(self.classifier_weights, str | os.PathLike | None):
            raise ValueError(f"classifier_weights must be a path or None, "
                             f"got {self.classifier_weights!r}")
        for name in ("terrain_pool", "terrain_pool_seed", "wide_map_cells"):
            object.__setattr__(self, name, integer_at_least(name, getattr(self, name), 0))
        for name in ("map_patch_cells", "navcam_width", "navcam_height", "render_width",
                     "render_height", "navcam_map_every", "navcam_map_px"):
            object.__setattr__(self, name, integer_at_least(name, getattr(self, name), 2))
        if self.wide_map_cells == 1:
            raise ValueError("wide_map_cells must be 0 (no wide map) or at least 2, got 1")
        if not isinstance(self.reward, RewardWeights):
            raise ValueError("reward must be a RewardWeights")
        if not isinstance(self.rover, RoverSpec):
            raise ValueError("rover must be a RoverSpec")
