"""Planning margins: what a plan keeps in hand for the rover that follows it.

A planner's footprint check keeps the rover's outline off impassable cells, but the rover
does not drive the plan exactly: it strays by its tracking error and understeers on soft
ground. :class:`PlanningMargins` holds the margins that the navigator and the task
sampler both plan with (the task sampler must admit only tasks that the navigator can
plan), and the functions below apply them to a cost map:

- :func:`edge_band`: impassable within ``margin_m`` of the map edge, where an episode ends
  ``left_map``;
- :func:`clearance_cost`: a passable band of ``clearance_m`` beside impassable ground
  (beyond the footprint's side), priced at ``clearance_cost``, then a decay to 0 over
  ``decay_m`` (Nav2's inflation layer: lethal, then inscribed, then a decaying cost); a
  plan keeps the band clear where there is room and may cross it, at that price, where
  there is none;
- :meth:`PlanningMargins.planning_rover`: the rover with its turning radius widened by the
  steering reserve, so that plans leave steering in hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.core.validation import positive, unit_interval

from .distance import edt


@dataclass(frozen=True)
class PlanningMargins:
    """Margins of a plan (metres; costs in [0, 1)).

    ``steer_reserve`` 0.2: plans curve at most ``1 - steer_reserve`` of the rover's largest
    curvature (6.25 m for R_mr = 5 m), the rest is the follower's for its corrections.
    ``clearance_m`` 0.25: the band beside impassable ground that plans keep clear, the
    follower's cross-track error (p90 target of the navigation benchmark), priced
    ``clearance_cost`` 0.9; past it the cost decays linearly from ``decay_cost`` 0.5 to 0
    over ``decay_m`` 0.5.
    """

    steer_reserve: float = 0.2
    clearance_m: float = 0.25
    clearance_cost: float = 0.9
    decay_m: float = 0.5
    decay_cost: float = 0.5

    def __post_init__(self) -> None:
        if unit_interval("steer_reserve", self.steer_reserve) >= 1.0:
            raise ValueError("steer_reserve must be < 1")
        for name in ("clearance_m", "decay_m"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("clearance_cost", "decay_cost"):
            if unit_interval(name, getattr(self, name)) >= 1.0:
                raise ValueError(f"{name} must be < 1 (the band stays passable)")

    def planning_rover(self, rover: RoverSpec) -> RoverSpec:
        """``rover`` with the turning radius plans use: R_mr / (1 - steer_reserve)."""
        return replace(rover, min_turn_radius_m=rover.min_turn_radius_m
                       / (1.0 - self.steer_reserve))


def edge_band(cost: np.ndarray, resolution: float, margin_m: float, rover: RoverSpec
              ) -> np.ndarray:
    """``cost`` (rows, cols) with the band along the edge impassable (1.0), so that a
    footprint clear of it keeps its centre ``margin_m`` inside the map whatever its
    heading (the footprint reaches at least half the rover's width from its centre)."""
    positive("resolution", resolution)
    out = np.array(cost, dtype=np.float32)
    edge = int(math.ceil(max(margin_m - rover.width_m / 2, 0.0) / resolution))
    if edge:
        out[:edge] = out[-edge:] = 1.0
        out[:, :edge] = out[:, -edge:] = 1.0
    return out


def clearance_cost(cost: np.ndarray, resolution: float, rover: RoverSpec,
                   margins: PlanningMargins) -> np.ndarray:
    """``cost`` (rows, cols) raised beside its impassable cells (>= 1): a cell whose
    distance to one exceeds half the rover's width by ``d`` (the rover's side, centred
    there, would pass ``d`` from it) costs at least ``clearance_cost`` for
    ``d < clearance_m`` and ``decay_cost * (1 - (d - clearance_m) / decay_m)`` past it."""
    positive("resolution", resolution)
    out = np.array(cost, dtype=np.float32)
    blocked = out >= 1.0
    if not blocked.any() or blocked.all():
        return out
    d = edt(~blocked) * resolution - rover.width_m / 2
    band = ~blocked & (d < margins.clearance_m)
    out[band] = np.maximum(out[band], margins.clearance_cost)
    if margins.decay_m > 0.0 and margins.decay_cost > 0.0:
        past = d - margins.clearance_m
        near = ~blocked & (past >= 0.0) & (past < margins.decay_m)
        lift = margins.decay_cost * (1.0 - past[near] / margins.decay_m)
        out[near] = np.maximum(out[near], lift)
    return out
