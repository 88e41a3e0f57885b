"""When the navigator plans, and when it keeps the plan it has.

:class:`ReplanPolicy` gives the *reason* for a plan (the table of
:mod:`marstta.nav.navigator`), or None, once per control step, and decides whether a new
plan replaces the current one. A map update (the Navcam map changed) asks for a search
only when the path ahead is blocked, or its cost per metre rose by more than
``keep_margin`` since it was last scored: most map updates only add ground beside the
path, and each search costs as much as the physics of several seconds.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from marstta.planners.metrics import path_length

from .params import NavigatorParams
from .pursuit import PurePursuit


class ProgressMonitor:
    """Stall detector over a window of ``steps`` control steps: stalled when the best
    progress so far (metres, larger is better) grew by less than ``fraction`` of the
    distance commanded over the window (metres the speed commands asked for)."""

    def __init__(self, steps: int, fraction: float) -> None:
        self._best: deque[float] = deque(maxlen=steps + 1)
        self._asked: deque[float] = deque(maxlen=steps + 1)
        self._fraction = fraction

    def reset(self) -> None:
        self._best.clear()
        self._asked.clear()

    def stalled(self, progress: float, commanded_m: float) -> bool:
        """Record one step (``progress`` so far, ``commanded_m`` asked for in the step)."""
        best = max(progress, self._best[-1]) if self._best else progress
        self._best.append(best)
        self._asked.append((self._asked[-1] if self._asked else 0.0) + abs(commanded_m))
        if len(self._best) < self._best.maxlen:
            return False
        asked = self._asked[-1] - self._asked[0]
        return asked > 0.0 and self._best[-1] - self._best[0] < self._fraction * asked


class ReplanPolicy:
    """The replan reasons of a navigator with ``params`` and control step ``dt_s``.

    ``path_score(poses)`` is the planner's objective of a path (N, 3) on the current
    map's cost, ``blocked(poses)`` True when it crosses an impassable cell."""

    def __init__(self, params: NavigatorParams, dt_s: float,
                 path_score: Callable[[np.ndarray], float],
                 blocked: Callable[[np.ndarray], bool], map_version: int) -> None:
        self.params = params
        self.monitor = ProgressMonitor(int(np.ceil(params.stall_time_s / dt_s)),
                                       params.stall_fraction)
        self._path_score = path_score
        self._blocked = blocked
        self._map_version = map_version
        self._plan_xy = np.zeros(2)
        self._per_m = 0.0

    def planned(self, xy: np.ndarray, map_version: int) -> None:
        """A plan was searched at ``xy`` on map ``map_version`` (adopted, kept or not)."""
        self._plan_xy = np.asarray(xy, dtype=np.float64).copy()
        self._map_version = map_version
        self.monitor.reset()

    def scored(self, pursuit: PurePursuit) -> None:
        """Remember the cost per metre of the path ahead on the current map."""
        self._per_m = self._cost_per_m(pursuit.remaining_poses())

    def _cost_per_m(self, poses: np.ndarray) -> float:
        length = path_length(poses)
        return self._path_score(poses) / length if length > 0.0 else 0.0

    def following(self, pursuit: PurePursuit, xy: np.ndarray, asked_m: float,
                  map_version: int) -> str | None:
        """The reason to plan while following a plan with ``pursuit`` at ``xy``, having
        asked for ``asked_m`` metres in the last step; None to go on (the stall monitor
        advances one step)."""
        p = self.params
        if self.monitor.stalled(pursuit.progress_m(xy), asked_m):
            return "stall"
        if pursuit.finished(xy):
            return "finished"
        if pursuit.cross_track_m(xy) > p.max_deviation_m:
            return "deviation"
        if map_version != self._map_version:
            self._map_version = map_version
            ahead = pursuit.remaining_poses()
            if self._blocked(ahead):
                return "blocked"
            per_m = self._cost_per_m(ahead)
            if per_m > (1.0 + p.keep_margin) * self._per_m:
                return "map_update"
            self._per_m = per_m
        if np.hypot(*(xy - self._plan_xy)) >= p.replan_distance_m:
            return "distance"
        return None

    def backing_out(self, pursuit: PurePursuit, xy: np.ndarray, asked_m: float) -> bool:
        """True when a back-out has ended: done, or stalled."""
        return pursuit.finished(xy) or self.monitor.stalled(pursuit.progress_m(xy), asked_m)

    def keeps(self, reason: str, new_score: float, current_score: float) -> bool:
        """True when the current plan stays for a ``distance`` or ``map_update`` plan:
        the new one is not ``keep_margin`` cheaper."""
        return (reason in ("distance", "map_update")
                and new_score > (1.0 - self.params.keep_margin) * current_score)
