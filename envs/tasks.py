"""Task sampling of ``MarsTTA-v0``: a start pose and a goal on passable ground.

A :class:`TaskSampler` holds one analysed terrain (its ground-truth cost map): starts and
goals are cells with no impassable cell within ``clearance_m`` (the rover fits there),
joined by ground with none within ``corridor_clearance_m`` (so the ground truth allows a
path), at a start-goal distance in a given range, away from the map edge; the start
heading is within 45 degrees of the goal's bearing.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.ndimage import maximum_filter

from marstta.core.grid import COST, GridMap
from marstta.core.validation import non_negative

#: Draws of a start before the sampler gives up on finding a goal at the distance asked.
MAX_START_DRAWS = 64


class TaskSampler:
    """Draws (start, goal) tasks on ``grid``'s ``cost`` layer (>= 1 impassable).

    ``clearance_m``: the ground within this of a start or goal is passable;
    ``corridor_clearance_m``: start and goal lie in one connected region of ground this
    clear of impassable cells.
    """

    def __init__(self, grid: GridMap, clearance_m: float, corridor_clearance_m: float) -> None:
        non_negative("clearance_m", clearance_m)
        non_negative("corridor_clearance_m", corridor_clearance_m)
        self.grid = grid
        impassable = grid[COST] >= 1.0
        reach = max(1, int(math.ceil(clearance_m / grid.resolution)))
        self._free = ~maximum_filter(impassable, size=2 * reach + 1)
        reach = max(1, int(math.ceil(corridor_clearance_m / grid.resolution)))
        corridor = ~maximum_filter(impassable, size=2 * reach + 1)
        self._region, _ = ndimage.label(corridor, structure=np.ones((3, 3)))

    def sample(self, rng: np.random.Generator, distance_m: tuple[float, float],
               edge_margin_m: float) -> tuple[np.ndarray, np.ndarray]:
        """A start pose (3,) x, y (m), yaw (rad) and a goal (2,) x, y (m) drawn with
        ``rng``, ``distance_m`` = (min, max) apart, at least ``edge_margin_m`` inside the map.

        Raises ``ValueError`` when the terrain has no such task.
        """
        g = self.grid
        m_cells = int(math.ceil(edge_margin_m / g.resolution))
        free = self._free.copy()
        free[:m_cells] = False
        free[-m_cells:] = False
        free[:, :m_cells] = False
        free[:, -m_cells:] = False
        cells = np.argwhere(free)
        if len(cells) < 2:
            raise ValueError("the terrain has no passable ground to start on")
        cell_region = self._region[cells[:, 0], cells[:, 1]]
        centres = g.origin + (cells[:, ::-1] + 0.5) * g.resolution
        lo, hi = distance_m
        for _ in range(MAX_START_DRAWS):
            i = rng.integers(len(centres))
            start = centres[i]
            d = np.hypot(*(centres - start).T)
            ok = np.flatnonzero((d >= lo) & (d <= hi) & (cell_region == cell_region[i]))
            if len(ok):
                goal = centres[ok[rng.integers(len(ok))]]
                bearing = math.atan2(goal[1] - start[1], goal[0] - start[0])
                yaw = bearing + float(rng.uniform(-math.pi / 4, math.pi / 4))
                return np.array([start[0], start[1], yaw]), goal.copy()
        raise ValueError("found no start and goal on passable ground at the requested distance")
