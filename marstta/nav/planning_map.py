"""The navigator's planning map: the env's perceived map turned into the cost it plans on.

:class:`PlanningMap` computes the TTA-GEP cost of the current map with the navigator's
analysis settings (cached per map version), applies the eq 11 attitude limit around the
rover, the map-edge band, the inflation and the clearance band of
:mod:`marstta.planners.margins`, and answers the navigator's questions of the ground:
is a point impassable, never seen, near the edge; would a plan's start footprint
fail; how far is the
rover's side from impassable ground.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.ndimage import binary_dilation

from marstta.core.grid import ELEVATION, LABEL
from marstta.core.rover import RoverSpec
from marstta.planners import PlannerParams
from marstta.planners.costmap import get_cost_map
from marstta.planners.distance import edt
from marstta.planners.hybrid_astar import start_collides
from marstta.planners.margins import clearance_cost, edge_band
from marstta.tta import MAX_PASSABLE_COST, TerrainFeatures, gep_cost, terrain_features

from .params import NavigatorParams


class PlanningMap:
    """Cost maps of ``perception`` (the env's perceived map) for one episode of a navigator
    with ``params``, a ``rover`` whose planning footprint has ``footprint_radius_m``, and
    the env's ``map_margin_m``."""

    def __init__(self, perception: Any, params: NavigatorParams, rover: RoverSpec,
                 map_margin_m: float, footprint_radius_m: float) -> None:
        self.map = perception
        self.params = params
        self.rover = rover
        self.map_margin_m = float(map_margin_m)
        self.footprint_radius_m = float(footprint_radius_m)
        self._static_version = -1
        self._features_version = -1
        self._clearance_version = -1
        self._level_version = -1
        self._occupancy_version = -1

    @property
    def grid(self):
        return self.map.grid

    @property
    def version(self) -> int:
        return self.map.version

    @property
    def inflation_m(self) -> float:
        p = self.params
        if p.inflate_m is not None:
            return p.inflate_m
        return self.rover.width_m / 2 if p.planner == "astar" else 0.0

    # ---- the cost -------------------------------------------------------------------
    def _features(self) -> TerrainFeatures:
        """The terrain features of the current map with the navigator's ``tta`` window and
        valid fraction: the map's own when they agree, else recomputed (cached per map
        version)."""
        m, tta = self.map, self.params.tta
        if (tta.window_cells(m.grid.resolution) == m.features.window
                and tta.min_valid_fraction == m.params.min_valid_fraction):
            return m.features
        if self._features_version != m.version:
            self._own_features = terrain_features(m.grid[ELEVATION], m.grid.resolution,
                                                  params=tta)
            self._features_version = m.version
        return self._own_features

    def zero_attitude_cost(self) -> np.ndarray:
        """The cost of the current map without the attitude check, cached per map version."""
        m = self.map
        if self._static_version != m.version:
            self._static_cost = gep_cost(self._features(), self._labels(), self.params.tta)
            self._static_version = m.version
        return self._static_cost

    def _labels(self) -> np.ndarray | None:
        """The map's labels when the cost is semantic and the map has labels, else None."""
        grid = self.map.grid
        return grid[LABEL] if self.params.semantic and LABEL in grid else None

    def cost_map(self, roll: float, pitch: float, xy: np.ndarray | None = None) -> np.ndarray:
        """TTA-GEP cost (rows, cols) of the planning grid, inflated: the eq 11 attitude
        limit of (``roll``, ``pitch``) rad within ``attitude_radius_m`` of the rover at
        ``xy`` (m; None: everywhere), zero attitude beyond; impassable within the env's
        ``map_margin_m`` of the edge; raised near impassable cells (``margins``). A new
        array the caller may write."""
        if roll == 0.0 and pitch == 0.0:
            return self.level_cost().copy()
        p = self.params
        tilted = gep_cost(self._features(), self._labels(), p.tta,
                          attitude=(math.degrees(pitch), math.degrees(roll)))
        if xy is None:
            return self._with_margins(tilted)
        cost = self.zero_attitude_cost().copy()
        near = self.disk(xy, p.attitude_radius_m)
        cost[near] = tilted[near]
        return self._with_margins(cost)

    def level_cost(self) -> np.ndarray:
        """:meth:`cost_map` at zero attitude, cached per map version (read only)."""
        if self._level_version != self.map.version:
            self._level_cost = self._with_margins(self.zero_attitude_cost())
            self._level_version = self.map.version
        return self._level_cost

    def _with_margins(self, cost: np.ndarray) -> np.ndarray:
        """``cost`` with the map-edge band, the inflation and the clearance band."""
        # the episode ends left_map when the rover's centre is within map_margin_m
        cost = edge_band(cost, self.grid.resolution, self.map_margin_m, self.rover)
        r = int(round(self.inflation_m / self.grid.resolution))
        if r > 0:
            yy, xx = np.ogrid[-r:r + 1, -r:r + 1]
            grown = binary_dilation(cost >= 1.0, structure=xx * xx + yy * yy <= r * r)
            cost[grown] = 1.0
        return clearance_cost(cost, self.grid.resolution, self.rover, self.params.margins)

    def disk(self, xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Boolean mask (rows, cols) of the cells within ``radius_m`` of ``xy``."""
        grid = self.grid
        rows, cols = np.ogrid[:grid.shape[0], :grid.shape[1]]
        r0, c0 = grid.world_to_cell(xy)
        r = radius_m / grid.resolution
        return (rows - r0) ** 2 + (cols - c0) ** 2 <= r * r

    def clear_disk(self, cost: np.ndarray, xy: np.ndarray, hazards: bool) -> None:
        """Impassable cells of ``cost`` under the footprint at ``xy`` (plus
        ``clear_margin_m``) become the costliest passable ones: the rover is already
        there. Only those closed by the attitude limit or the inflation, unless
        ``hazards``: then those of impassable ground too."""
        radius = self.footprint_radius_m + self.params.clear_margin_m
        disk = self.disk(xy, radius) & (cost >= 1.0)
        if not hazards:
            disk &= self.zero_attitude_cost() < 1.0
        cost[disk] = MAX_PASSABLE_COST

    def unseen(self) -> np.ndarray | None:
        """Cells (rows, cols) of the map without elevation (never seen), or None when
        every cell has one (the ground truth)."""
        unseen = ~np.isfinite(self.grid[ELEVATION])
        return unseen if unseen.any() else None

    def reverse_ground(self, cost: np.ndarray, xy: np.ndarray) -> np.ndarray | None:
        """The ground reverse legs may cross: ``cost`` with the unseen cells impassable,
        except within ``blind_radius_m`` of the rover at ``xy``; None when the whole map
        has been seen."""
        unseen = self.unseen()
        if unseen is None:
            return None
        blind = unseen & ~self.disk(xy, self.params.blind_radius_m)
        if not blind.any():
            return None
        rev = cost.copy()
        rev[blind] = 1.0
        return rev

    # ---- questions of the ground ----------------------------------------------------
    def near_edge(self, xy: np.ndarray) -> bool:
        """True when a point of ``xy`` (N, 2) lies within the env's ``map_margin_m`` of
        the map edge (or off the map), where the episode would end ``left_map``."""
        grid = self.grid
        lo = np.asarray(grid.origin) + self.map_margin_m
        hi = (np.asarray(grid.origin) + np.array(grid.shape[::-1]) * grid.resolution
              - self.map_margin_m)
        return bool(((xy < lo) | (xy > hi)).any())

    def any_impassable(self, xy: np.ndarray, outside_blocks: bool) -> bool:
        """True when a world point of ``xy`` (N, 2) is on an impassable cell of the current
        map (at zero attitude), or off the map when ``outside_blocks``."""
        cost = self.zero_attitude_cost()
        inside = self.grid.contains(xy)
        if outside_blocks and not inside.all():
            return True
        row, col = self.grid.world_to_cell(xy[inside]).T
        return bool((cost[row, col] >= 1.0).any())

    def blind(self, xy: np.ndarray) -> bool:
        """True when a point of ``xy`` (N, 2) lies on a cell never seen."""
        unseen = self.unseen()
        if unseen is None:
            return False
        row, col = self.grid.world_to_cell(xy).T
        return bool(unseen[row, col].any())

    def footprint_occupied(self, pose: np.ndarray, params: PlannerParams) -> bool:
        """True when the planner's own footprint check (``params``: its rover and margins)
        fails at ``pose`` (x, y, yaw) on impassable ground (zero attitude) or the map
        edge band: a plan from there would fail at once. The map is built once per map
        version (a retrace asks it of every pose of the track)."""
        if self._occupancy_version != self.map.version:
            cost = edge_band(self.zero_attitude_cost(), self.grid.resolution,
                             self.map_margin_m, self.rover)
            self._occupancy = get_cost_map(cost, self.grid.resolution,
                                           tuple(self.grid.origin))
            self._occupancy_version = self.map.version
        return start_collides(self._occupancy, tuple(pose[:3]), params)

    def side_clearance_m(self, xy: np.ndarray) -> float:
        """Distance (m) from the side of the rover centred at ``xy`` (2,) to the nearest
        impassable cell (zero attitude; negative when the footprint's inscribed disk
        reaches one, inf with none on the map), cached per map version."""
        if self._clearance_version != self.map.version:
            blocked = self.zero_attitude_cost() >= 1.0
            self._distance_m = (edt(~blocked) * self.grid.resolution if blocked.any()
                                else np.full(blocked.shape, np.inf))
            self._clearance_version = self.map.version
        if not self.grid.contains(np.asarray(xy)[None])[0]:
            return 0.0
        r, c = self.grid.world_to_cell(np.asarray(xy))
        return float(self._distance_m[r, c]) - self.rover.width_m / 2
