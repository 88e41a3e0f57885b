"""Task sampling of ``MarsTTA-v0``: a start pose and a goal on passable ground.

A :class:`TaskSampler` holds one analysed terrain (its ground-truth map): starts and
goals are cells with no impassable cell within ``clearance_m`` (the rover fits there),
joined by ground with none within ``corridor_clearance_m`` (so the ground truth allows a
path), at a start-goal distance in a given range, away from the map edge; the start
heading is within 45 degrees of the goal's bearing. Three families (:data:`TASK_FAMILIES`):

* ``any``: the first such task drawn;
* ``crossing``: the straight segment from start to goal crosses at least
  ``min_sand_m`` of sand (or, when half the starts drawn offer no such goal,
  impassable ground);
* ``hazard``: the start faces the goal, and the straight segment runs over at least
  ``min_trap_m`` (:data:`HAZARD_MIN_TRAP_M`) of entrapping sand under its centre line
  and both wheel tracks (``track_m`` apart) at once
  (:data:`marstta.envs.soils.ENTRAPPING_SAND_KINDS`, drift sand: the soil validation's
  flat strips of it entrap the rover within a metre), before it meets any other
  impassable ground and descending less than :data:`HAZARD_MAX_DOWNHILL_DEG`: a rover
  that drives the line is entrapped (a soil rule, checked in the simulator by
  ``tests/bench/test_suite_v2.py``; a simulated drive at every reset would cost seconds
  per candidate).

``crossing`` and ``hazard`` tasks are kept only when a ``feasible(start, goal)`` check
passes from every pose of :func:`perturbed_starts` (the env's check is a
:class:`ReferencePlan`: hybrid A* with the navigator's margins on the ground-truth cost),
so that a safe route exists from wherever the rover settles, not only from the exact pose
drawn (a knife-edge start: the 1 s settle moves the rover about 1.3 cm and 0.26 deg).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.ndimage import maximum_filter

from marstta.core.classes import TerrainClass
from marstta.core.grid import COST, ELEVATION, GROUND, LABEL, GridMap
from marstta.core.rover import RoverSpec
from marstta.core.validation import non_negative, positive
from marstta.planners import PlannerParams, plan
from marstta.planners.margins import PlanningMargins, clearance_cost, edge_band

from .soils import ENTRAPPING_GROUND_IDS

#: Draws of a start before the sampler gives up on finding a goal at the distance asked.
MAX_START_DRAWS = 64
#: Task families of :meth:`TaskSampler.sample`.
TASK_FAMILIES = ("any", "crossing", "hazard")
#: ``crossing``, ``hazard``: candidate goals scored per start, feasibility checks per
#: start and in all (a check is one candidate, from every pose of :func:`perturbed_starts`).
CROSSING_CANDIDATES = 64
CROSSING_CHECKS = 3
MAX_FEASIBILITY_CHECKS = 16
#: The start perturbations a task must survive: every corner of +-``START_JITTER_M``
#: along and across the heading and +-``START_JITTER_DEG`` of yaw, about twice what the
#: settle before the first observation moves the rover (1.3 cm, 0.26 deg measured).
START_JITTER_M = 0.02
START_JITTER_DEG = 1.0

#: ``hazard``: metres of the segment with all the rover's wheels on entrapping sand. The
#: soil validation's rover stalls about 0.9 m into a flat strip of drift sand, when its
#: rear wheels are in too (docs/benchmarks.md, section soil); 3 m leaves twice that.
HAZARD_MIN_TRAP_M = 3.0
#: ``hazard``: the steepest mean descent (deg) of that stretch. Drift sand's drawbar pull
#: is below -0.11 of the load at every slip (the soil validation's table), so gravity
#: pulls the rover through only down a grade of about 6.4 deg; half of it.
HAZARD_MAX_DOWNHILL_DEG = 3.0

#: Limits of the reference plan (expansions bound it, as the navigator's searches, so a
#: task does not depend on the machine's speed; the time is only a guard against a hang,
#: far above any search: the first plan of a process with a cold numba cache spends minutes
#: compiling inside it on a loaded machine, and a tighter guard then changed the task).
REFERENCE_EXPANSIONS = 300_000
REFERENCE_TIME_S = 900.0


def perturbed_starts(pose: np.ndarray) -> np.ndarray:
    """(9, 3) poses x, y (m), yaw (rad): ``pose`` itself first, then the 8 corners of
    +-:data:`START_JITTER_M` along and across its heading and +-:data:`START_JITTER_DEG`."""
    x, y, yaw = (float(v) for v in pose)
    d, a = START_JITTER_M, math.radians(START_JITTER_DEG)
    corners = np.array([(u, v, w) for u in (-d, d) for v in (-d, d) for w in (-a, a)])
    c, s = math.cos(yaw), math.sin(yaw)
    offsets = np.column_stack([c * corners[:, 0] - s * corners[:, 1],
                               s * corners[:, 0] + c * corners[:, 1], corners[:, 2]])
    return np.vstack([[x, y, yaw], np.array([x, y, yaw]) + offsets])


class ReferencePlan:
    """The feasibility check of a task: hybrid A* with reverse legs, planning as the
    navigator does (:mod:`marstta.planners.margins`): at its planning radius
    (``margins.planning_rover``: R_mr with the steering reserve), with the footprint of
    ``rover``, the map-edge band of ``map_margin_m`` impassable and the clearance band's
    cost, on ``grid``'s ground-truth ``cost``; ``check(start, goal)`` is True when it
    reaches within ``goal_tolerance_m`` of ``goal`` (m) from ``start`` (x, y, yaw).

    Forward-only (the paper's planner) admits few: 2 of 126 candidate crossing tasks on
    ``sand_field`` terrains 0-2, whose starts have 1 m of clearance, against the first
    candidate of every task with reverse legs (measured at R_mr).
    """

    def __init__(self, grid: GridMap, rover: RoverSpec, map_margin_m: float,
                 goal_tolerance_m: float, margins: PlanningMargins | None = None) -> None:
        margins = PlanningMargins() if margins is None else margins
        cost = edge_band(grid[COST], grid.resolution, map_margin_m, rover)
        self.cost = clearance_cost(cost, grid.resolution, rover, margins)
        self.grid = grid
        self.params = PlannerParams(rover=margins.planning_rover(rover),
                                    max_expansions=REFERENCE_EXPANSIONS,
                                    max_time_s=REFERENCE_TIME_S, allow_reverse=True,
                                    goal_tolerance_m=goal_tolerance_m,
                                    goal_tolerance_yaw_deg=180.0)

    def __call__(self, start: np.ndarray, goal: np.ndarray) -> bool:
        try:
            return plan(self.cost, start, goal, resolution=self.grid.resolution,
                        origin=self.grid.origin, planner="hybrid_astar",
                        params=self.params).ok
        except ValueError:  # start or goal on ground the analysis forbids
            return False


@dataclass(frozen=True)
class Task:
    """A drawn task: ``start`` (3,) x, y (m), yaw (rad); ``goal`` (2,) x, y (m); its
    ``family``; and what the straight segment between them crosses: ``sand_m`` of sand,
    ``blocked_m`` of impassable ground and ``trap_m``, the longest run of entrapping
    sand before any other impassable ground (metres along the segment; 0 when the
    sampler has no ground map)."""

    start: np.ndarray
    goal: np.ndarray
    family: str
    sand_m: float
    blocked_m: float
    trap_m: float = 0.0


class TaskSampler:
    """Draws (start, goal) tasks on ``grid``'s ``cost`` layer (>= 1 impassable).

    ``clearance_m``: the ground within this of a start or goal is passable;
    ``corridor_clearance_m``: start and goal lie in one connected region of ground this
    clear of impassable cells; ``grounds``: a map with the wheel model's ``ground`` layer
    (:func:`marstta.envs.soils.ground_map`), where the ``hazard`` family finds its
    entrapping sand (None: no hazard tasks).
    """

    def __init__(self, grid: GridMap, clearance_m: float, corridor_clearance_m: float,
                 grounds: GridMap | None = None) -> None:
        non_negative("clearance_m", clearance_m)
        non_negative("corridor_clearance_m", corridor_clearance_m)
        self.grid = grid
        impassable = grid[COST] >= 1.0
        reach = max(1, int(math.ceil(clearance_m / grid.resolution)))
        self._free = ~maximum_filter(impassable, size=2 * reach + 1)
        reach = max(1, int(math.ceil(corridor_clearance_m / grid.resolution)))
        corridor = ~maximum_filter(impassable, size=2 * reach + 1)
        self._region, _ = ndimage.label(corridor, structure=np.ones((3, 3)))
        self._traps = None
        if grounds is not None:
            self._traps = GridMap.from_layers(grounds.resolution, grounds.origin, **{
                LABEL: np.isin(grounds[GROUND], ENTRAPPING_GROUND_IDS).astype(np.uint8)})

    @staticmethod
    def _lines(starts: np.ndarray, goals: np.ndarray, step_m: float
               ) -> tuple[np.ndarray, np.ndarray]:
        """Points (K, n, 2) every ``step_m`` at most on the segments from ``starts``
        ((2,) or (K, 2)) to ``goals`` (K, 2), and each segment's sample spacing (K,) (m)."""
        starts = np.broadcast_to(starts, goals.shape)
        length = np.hypot(*(goals - starts).T)
        n = max(2, int(np.ceil(length.max() / step_m)) + 1)
        t = np.linspace(0.0, 1.0, n)
        pts = starts[:, None, :] + t[None, :, None] * (goals - starts)[:, None, :]
        return pts, length / (n - 1)

    def segment(self, start_xy: np.ndarray, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Metres of sand and of impassable ground (K,) on the straight segments from
        ``start_xy`` (2,) to each of ``goals`` (K, 2), sampled every half cell."""
        g = self.grid
        pts, ds = self._lines(start_xy, np.atleast_2d(goals), g.resolution / 2)
        sand = (g.sample(LABEL, pts, fill=0) == TerrainClass.SAND) if LABEL in g else \
            np.zeros(pts.shape[:2], bool)
        blocked = g.sample(COST, pts, fill=1.0) >= 1.0
        return (sand * ds[:, None]).sum(axis=1), (blocked * ds[:, None]).sum(axis=1)

    def trap_run(self, start_xy: np.ndarray, goals: np.ndarray, track_m: float) -> np.ndarray:
        """Metres (K,) of the longest stretch of the segments from ``start_xy`` (2,) to each
        of ``goals`` (K, 2) that a rover driving them meets with all its wheels on
        entrapping sand: the centre line and the two lines ``track_m / 2`` to either side
        (its wheel tracks) all on it, before any of them meets impassable ground that is
        not sand; of such a stretch, the longest part from where the rover enters it whose
        mean grade descends less than :data:`HAZARD_MAX_DOWNHILL_DEG` (the ground truth's
        elevation; flat without one); 0 without a ground map."""
        goals = np.atleast_2d(goals)
        if self._traps is None:
            return np.zeros(len(goals))
        g, t = self.grid, self._traps
        d = goals - start_xy
        side = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(*d.T)[:, None]  # (K, 2) left
        centre, ds = self._lines(start_xy, goals, t.resolution / 2)
        trap, first = None, None
        for k in (0.0, -0.5, 0.5):
            pts = centre + (k * track_m * side)[:, None, :]
            on = t.sample(LABEL, pts, fill=0) > 0
            other = g.sample(COST, pts, fill=1.0) >= 1.0
            if LABEL in g:
                other &= g.sample(LABEL, pts, fill=0) != TerrainClass.SAND
            hit = np.where(other.any(axis=1), other.argmax(axis=1), other.shape[1])
            if trap is None:
                trap, first = on, hit
            else:
                trap, first = trap & on, np.minimum(first, hit)
        idx = np.arange(trap.shape[1])
        trap &= idx[None, :] < first[:, None]
        last_off = np.maximum.accumulate(np.where(trap, -1, idx), axis=1)
        run = idx - last_off  # samples of the stretch so far, at each sample (0 off it)
        z = g.sample(ELEVATION, centre, fill=0.0) if ELEVATION in g else \
            np.zeros(trap.shape)
        entry = np.take_along_axis(z, np.clip(last_off + 1, 0, len(idx) - 1), axis=1)
        steep = z - entry < -math.tan(math.radians(HAZARD_MAX_DOWNHILL_DEG)) * run * ds[:, None]
        return np.where(steep, 0, run).max(axis=1) * ds

    def sample(self, rng: np.random.Generator, distance_m: tuple[float, float],
               edge_margin_m: float, family: str = "any", min_sand_m: float = 2.0,
               feasible: Callable[[np.ndarray, np.ndarray], bool] | None = None,
               min_trap_m: float = HAZARD_MIN_TRAP_M, track_m: float = 1.0) -> Task:
        """A :class:`Task` of ``family`` drawn with ``rng``: start and goal
        ``distance_m`` = (min, max) apart, at least ``edge_margin_m`` inside the map; for
        ``crossing``, a segment with ``min_sand_m`` of sand (else impassable ground); for
        ``hazard``, a start facing the goal and a segment with ``min_trap_m`` of
        entrapping sand on each of its lines (:meth:`trap_run`, wheel tracks ``track_m``
        apart); for both, ``feasible(pose, goal)`` true from every pose of
        :func:`perturbed_starts` (None: not checked).

        Raises ``ValueError`` for an unknown family or when the terrain has no such task.
        """
        if family not in TASK_FAMILIES:
            raise ValueError(f"task family must be one of {TASK_FAMILIES}, got {family!r}")
        positive("min_sand_m", min_sand_m)
        positive("min_trap_m", min_trap_m)
        positive("track_m", track_m)
        if family == "hazard" and self._traps is None:
            raise ValueError("the hazard family needs the sampler's ground map (grounds)")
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
            elif family == "crossing":
                # sand first; impassable ground only when half the draws found no sand
                goals = self._crossing_goals(start, centres[ok], rng, min_sand_m,
                                             sand_only=draw < MAX_START_DRAWS // 2)
            else:
                goals = self._hazard_goals(start, centres[ok], rng, min_trap_m, track_m)
            for goal in goals:
                bearing = math.atan2(goal[1] - start[1], goal[0] - start[0])
                turn = 0.0 if family == "hazard" else float(rng.uniform(-math.pi / 4,
                                                                         math.pi / 4))
                pose = np.array([start[0], start[1], bearing + turn])
                if family != "any" and feasible is not None:
                    if checks == 0:
                        raise ValueError(f"no {family!r} task passed the feasibility check in "
                                         f"{MAX_FEASIBILITY_CHECKS} tries")
                    checks -= 1
                    if not all(feasible(p, goal) for p in perturbed_starts(pose)):
                        continue
                sand, blocked = self.segment(start, goal)
                trap = self.trap_run(start, goal, track_m)
                return Task(pose, goal.copy(), family, float(sand[0]), float(blocked[0]),
                            float(trap[0]))
        raise ValueError(f"found no {family!r} task on passable ground at the requested "
                         f"distance")

    def _crossing_goals(self, start: np.ndarray, candidates: np.ndarray,
                        rng: np.random.Generator, min_sand_m: float, sand_only: bool
                        ) -> np.ndarray:
        """Up to :data:`CROSSING_CHECKS` goals among ``candidates`` (K, 2) whose segment
        from ``start`` crosses ``min_sand_m`` of sand, else (unless ``sand_only``)
        impassable ground; in random order."""
        goals = candidates[rng.permutation(len(candidates))[:CROSSING_CANDIDATES]]
        sand, blocked = self.segment(start, goals)
        crossing = np.flatnonzero(sand >= min_sand_m)
        if not len(crossing) and not sand_only:
            crossing = np.flatnonzero(blocked > 0.0)
        return goals[crossing[:CROSSING_CHECKS]]

    def _hazard_goals(self, start: np.ndarray, candidates: np.ndarray,
                      rng: np.random.Generator, min_trap_m: float, track_m: float
                      ) -> np.ndarray:
        """Up to :data:`CROSSING_CHECKS` goals among ``candidates`` (K, 2) whose segment
        from ``start`` runs over ``min_trap_m`` of entrapping sand (:meth:`trap_run`); in
        random order."""
        goals = candidates[rng.permutation(len(candidates))[:CROSSING_CANDIDATES]]
        trap = self.trap_run(start, goals, track_m)
        return goals[np.flatnonzero(trap >= min_trap_m)[:CROSSING_CHECKS]]
