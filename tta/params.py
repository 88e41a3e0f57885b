"""Parameters of the TTA-GEP traversability analysis (paper section 3.3, Table 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from marstta.core.classes import NUM_CLASSES, TerrainClass
from marstta.core.grid import odd_cells
from marstta.core.validation import positive, unit_interval

#: Cell side of the paper's maps (m), at which Table 3's window is 25 cells.
PAPER_RESOLUTION_M = 0.02


def _default_semantic_cost() -> tuple[float, ...]:
    cost = {
        TerrainClass.SOIL: 0.0,  # least resistance, the preferred ground
        TerrainClass.BEDROCK: 0.4,  # traversable, but wears the wheels
        TerrainClass.ROCK: 1.0,  # impassable (paper 3.3)
        TerrainClass.ROVER: 1.0,  # the rover's own body: never a place to drive
        TerrainClass.SKY: 1.0,  # a sky label on the ground is a mapping error: be safe
        TerrainClass.RIDGE: 1.0,  # impassable (paper 3.3)
        TerrainClass.TRACE: 0.05,  # compacted, already driven soil
        TerrainClass.SAND: 1.0,  # impassable: wheels sink (paper 3.2, 3.3)
        TerrainClass.HOLE: 1.0,  # sampling pit: a wheel trap, and science to preserve
    }
    return tuple(cost[c] for c in TerrainClass)


@dataclass(frozen=True)
class TTAParams:
    """All parameters of the terrain traversability analysis, with the paper's defaults.

    Geometry (equations 2-10) and the GEP cost (equations 11-12):

    ============================  =========  ==============================================
    field                          default    meaning
    ============================  =========  ==============================================
    ``window_m``                   0.5        plane-fit window side, metres (a wheel pair);
                                              25 cells at the paper's 0.02 m, see
                                              :meth:`window_cells`
    ``min_valid_fraction``         0.5        fraction of known cells a window needs
    ``height_threshold_m``         0.15       step H above which a cell is impassable
    ``slope_threshold_deg``        10.0       slope above which a cell is impassable
    ``roughness_threshold_m``      0.03       roughness above which a cell is impassable
    ``safe_pitch_deg``             15.0       s_pitch of equation 11
    ``safe_roll_deg``              15.0       s_roll of equation 11
    ``weight_slope``               0.5        P_s of equation 12
    ``weight_step``                0.25       P_h of equation 12
    ``weight_semantic``            0.15       P_tc of equation 12
    ``weight_roughness``           0.1        P_r of equation 12
    ``semantic_cost``              see below  S_tc per class id, in [0, 1], 1 = impassable
    ``unlabeled_semantic_cost``    0.5        S_tc of a cell whose label is unknown (255)
    ``unknown_cost``               0.5        cost of a cell without valid geometry
    ============================  =========  ==============================================

    Default ``semantic_cost``: soil 0, trace 0.05, bedrock 0.4, and 1 (impassable)
    for rock, ridge, sand, hole, rover and sky.

    ``unknown_cost`` defaults to 0.5: unseen ground is neither free nor forbidden,
    so a planner may cross it when nothing better is known but prefers mapped soil.
    """

    window_m: float = 0.5
    min_valid_fraction: float = 0.5
    height_threshold_m: float = 0.15
    slope_threshold_deg: float = 10.0
    roughness_threshold_m: float = 0.03
    safe_pitch_deg: float = 15.0
    safe_roll_deg: float = 15.0
    weight_slope: float = 0.5
    weight_step: float = 0.25
    weight_semantic: float = 0.15
    weight_roughness: float = 0.1
    semantic_cost: tuple[float, ...] = field(default_factory=_default_semantic_cost)
    unlabeled_semantic_cost: float = 0.5
    unknown_cost: float = 0.5

    def __post_init__(self) -> None:
        positive("window_m", self.window_m)
        v = unit_interval("min_valid_fraction", self.min_valid_fraction)
        if v == 0.0:
            raise ValueError("min_valid_fraction must be > 0")
        positive("height_threshold_m", self.height_threshold_m)
        slope = positive("slope_threshold_deg", self.slope_threshold_deg)
        if slope >= 90.0:
            raise ValueError(f"slope_threshold_deg must be < 90, got {slope}")
        positive("roughness_threshold_m", self.roughness_threshold_m)
        positive("safe_pitch_deg", self.safe_pitch_deg)
        positive("safe_roll_deg", self.safe_roll_deg)
        weights = {
            "weight_slope": self.weight_slope,
            "weight_step": self.weight_step,
            "weight_semantic": self.weight_semantic,
            "weight_roughness": self.weight_roughness,
        }
        total = sum(unit_interval(k, w) for k, w in weights.items())
        if not math.isclose(total, 1.0, abs_tol=1e-6):
            raise ValueError(f"weight_slope + weight_step + weight_semantic + weight_roughness "
                             f"must sum to 1, got {total:.6g}")
        if len(self.semantic_cost) != NUM_CLASSES:
            raise ValueError(f"semantic_cost needs {NUM_CLASSES} entries (one per class id), "
                             f"got {len(self.semantic_cost)}")
        for cls, c in zip(TerrainClass, self.semantic_cost, strict=True):
            unit_interval(f"semantic_cost[{cls.name.lower()}]", c)
        unit_interval("unlabeled_semantic_cost", self.unlabeled_semantic_cost)
        unit_interval("unknown_cost", self.unknown_cost)

    def window_cells(self, resolution: float) -> int:
        """The plane-fit window at ``resolution`` (m): an odd number of cells >= 3."""
        return odd_cells(self.window_m, resolution)
