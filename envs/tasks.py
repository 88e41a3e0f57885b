"""Task sampling of ``MarsTTA-v0``: a start pose and a goal on passable ground.

A :class:`TaskSampler` holds one analysed terrain (its ground-truth map): starts and
goals are cells with no impassable cell within ``clearance_m`` (the rover fits there),
joined by ground with none within ``corridor_clearance_m`` (so the ground truth allows a
path), at a start-goal distance in a given range, away from the map edge; the start
heading is within 45 degrees of the goal's bearing. Two families (:data:`TASK_FAMILIES`):

* ``any``: the first such task drawn;
* ``crossing``: the straight segment from start to goal crosses at least
  ``min_sand_m`` of sand (or, when half the starts drawn offer no such goal,
  impassable ground),
  and a reference plan of the rover (a ``feasible`` check: the env uses hybrid A* with
  reverse legs on the ground-truth cost) reaches the goal, so the rover can drive out
  of its start.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.ndimage import maximum_filter

from marstta.core.classes import TerrainClass
from marstta.core.grid import COST, LABEL, GridMap
from marstta.core.validation import non_negative, positive

#: Draws of a start before the sampler gives up on finding a goal at the distance asked.
MAX_START_DRAWS = 64
#: Task families of :meth:`TaskSampler.sample`.
TASK_FAMILIES = ("any", "crossing")
#: ``crossing``: candidate goals scored per start, feasibility checks per start and in all.
CROSSING_CANDIDATES = 64
CROSSING_CHECKS = 3
MAX_FEASIBILITY_CHECKS = 16


@dataclass(frozen=True)
class Task:
    """A drawn task: ``start`` (3,) x, y (m), yaw (rad); ``goal`` (2,) x, y (m); its
    ``family``; and what the straight segment between them crosses: ``sand_m`` of sand
    and ``blocked_m`` of impassable ground (metres along the segment)."""

    start: np.ndarray
    goal: np.ndarray
    family: str
    sand_m: float
    blocked_m: float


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

    def segment(self, start_xy: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Metres of sand and of impassable ground (K,) on the straight segments from
        ``start_xy`` (2,) to each of ``goals`` (K, 2), sampled every half cell."""
        g = self.grid
        goals = np.atleast_2d(goals)
        length = np.hypot(*(goals - start_xy).T)
        n = max(2, int(np.ceil(length.max() / (g.resolution / 2))) + 1)
        t = np.linspace(0.0, 1.0, n)
        pts = start_xy + t[None, :, None] * (goals - start_xy)[:, None, :]  # (K, n, 2)
        ds = (length / (n - 1))[:, None]
        sand = (g.sample(LABEL, pts, fill=0) == TerrainClass.SAND) if LABEL in g else \
            np.zeros(pts.shape[:2], bool)
        blocked = g.sample(COST, pts, fill=1.0) >= 1.0
        return (sand * ds).sum(axis=1), (blocked * ds).sum(axis=1)

    def sample(self, rng: np.random.Generator, distance_m: tuple[float, float],
               edge_margin_m: float, family: str = "any", min_sand_m: float = 2.0,
               feasible: Callable[[np.ndarray, np.ndarray], bool] | None = None) -> Task:
        """A :class:`Task` of ``family`` drawn with ``rng``: start and goal
        ``distance_m`` = (min, max) apart, at least ``edge_margin_m`` inside the map; for
        ``crossing``, a segment with ``min_sand_m`` of sand (else impassable ground) and
        ``feasible(start, goal)`` true (None: not checked).

        Raises ``ValueError`` for an unknown family or when the terrain has no such task.
        """
        if family not in TASK_FAMILIES:
            raise ValueError(f"task family must be one of {TASK_FAMILIES}, got {family!r}")
        positive("min_sand_m", min_sand_m)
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
        checks = MAX_FEASIBILITY_CHECKS
        for draw in range(MAX_START_DRAWS):
            i = rng.integers(len(centres))
            start = centres[i]
            d = np.hypot(*(centres - start).T)
            ok = np.flatnonzero((d >= lo) & (d <= hi) & (cell_region == cell_region[i]))
            if not len(ok):
                continue
            if family == "any":
                goals = centres[ok[[rng.integers(len(ok))]]]
            else:
                # sand first; impassable ground only when half the draws found no sand
                goals = self._crossing_goals(start, centres[ok], rng, min_sand_m,
                                             sand_only=draw < MAX_START_DRAWS // 2)
            for goal in goals:
                bearing = math.atan2(goal[1] - start[1], goal[0] - start[0])
                yaw = bearing + float(rng.uniform(-math.pi / 4, math.pi / 4))
                pose = np.array([start[0], start[1], yaw])
                if family != "any" and feasible is not None:
                    if checks == 0:
                        raise ValueError(f"no {family!r} task passed the feasibility check in "
                                         f"{MAX_FEASIBILITY_CHECKS} tries")
                    checks -= 1
                    if not feasible(pose, goal):
                        continue
                sand, blocked = self.segment(start, goal)
                return Task(pose, goal.copy(), family, float(sand[0]), float(blocked[0]))
        raise ValueError(f"found no {family!r} task on passable ground at the requested "
                         f"distance")

    def _crossing_goals(self, start: np.ndarray, candidates: np.ndarray,
                        rng: np.random.Generator, min_sand_m: float, sand_only: bool
                        ) -> np.ndarray:
        """Up to :data:`CROSSING_CHECKS` goals among ``candidates`` (K, 2) whose segment
        from ``start`` crosses ``min_sand_m`` of sand, else (unless ``sand_only``)
        impassable ground; in random order."""
        pick = rng.permutation(len(candidates))[:CROSSING_CANDIDATES]
        goals = candidates[pick]
        sand, blocked = self.segment(start, goals)
        crossing = np.flatnonzero(sand >= min_sand_m)
        if not len(crossing) and not sand_only:
            crossing = np.flatnonzero(blocked > 0.0)
        return goals[crossing[:CROSSING_CHECKS]]
