"""The result every planner returns."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Status codes of the numba searches and their names in :class:`PlanResult`.
OK, NO_PATH, TIMEOUT = 0, 1, 2
STATUSES = ("ok", "no_path", "timeout")


@dataclass
class PlanResult:
    """Outcome of one planning query.

    ``status``: "ok", "no_path" or "timeout". ``poses`` (N, 3) float64 x, y (metres),
    yaw (rad) from the start pose; empty (0, 3) for "no_path", the best partial path
    for "timeout". ``length_m``: polyline length. ``cost``: integrated terrain cost
    ``sum c ds`` along the poses (metres of cost-1 ground). ``expansions``: nodes
    expanded. ``time_s``: wall time of the whole query (input checks, map preparation,
    heuristic, search). ``info``: timing breakdown (``validate_s``, ``prepare_s``,
    ``heuristic_s``, ``search_s``; hybrid A* also ``search_cpu_s``, the thread's CPU
    time in the search) and flags. ``message``:
    why, when not "ok".
    """

    status: str
    poses: np.ndarray
    length_m: float
    cost: float
    expansions: int
    time_s: float
    planner: str
    message: str = ""
    info: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when ``status == "ok"``."""
        return self.status == "ok"
