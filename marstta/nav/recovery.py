"""Recovery behaviours of the navigator: how it gets out, never deeper in.

Each behaviour has a ``name`` that the replan record uses (``Replan.mode`` of a
``backout`` entry, or of the ``wait`` entry):

============  ==========================================================================
name          what it does
============  ==========================================================================
retrace       back along the track the rover drove *following plans* (never along an
              earlier back-out: what a back-out retraces leaves the track), ``backout_m``
              after a stall or failed plan, or to the newest pose whose footprint was
              clear when the rover stands on impassable ground (start occupied); straight
              back along the heading when the track is too short
back_down     the same retrace when the roll or pitch went over the limit
wait          a failed plan with no back-out left is retried after ``retry_after_s``
============  ==========================================================================

The behaviours only make paths and keep counts; the navigator sequences them.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable

import numpy as np

#: Names of the recovery behaviours.
RECOVERIES = ("retrace", "back_down", "wait")
#: Spacing (m) of the poses of a back-out path.
BACKOUT_SPACING_M = 0.1


class ForwardTrack:
    """The poses (x, y, yaw) the rover drove while following plans, oldest first, at most
    ``max_poses``; a back-out takes the poses it retraces off the end."""

    def __init__(self, max_poses: int) -> None:
        self._poses: deque[np.ndarray] = deque(maxlen=max_poses)

    def add(self, pose: np.ndarray) -> None:
        self._poses.append(np.asarray(pose, dtype=np.float64).copy())

    def __len__(self) -> int:
        return len(self._poses)

    def newest_first(self) -> np.ndarray:
        """(N, 3) the track, newest first ((0, 3) when empty)."""
        return np.array(self._poses)[::-1] if self._poses else np.zeros((0, 3))

    def drop_newest(self, n: int) -> None:
        for _ in range(min(n, len(self._poses))):
            self._poses.pop()


def driven_m(poses: np.ndarray) -> np.ndarray:
    """(N,) the distance (m) along ``poses`` (N, 3) from the first to each."""
    return np.r_[0.0, np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))]


def thin(poses: np.ndarray, spacing_m: float = BACKOUT_SPACING_M) -> np.ndarray:
    """``poses`` (N, 3) with one pose per ``spacing_m`` of travel (the first kept)."""
    bins = np.floor(driven_m(poses) / spacing_m)
    return poses[np.r_[True, np.diff(bins) > 0]]


class Retrace:
    """Back-out paths along a :class:`ForwardTrack` (the ``retrace`` and ``back_down``
    behaviours). ``clear(poses)`` True when the poses (N, 3) may be driven where the track
    does not reach (straight back along the heading); ``on_map(poses)`` True when they lie
    on the map (the track is trusted otherwise: the rover drove it, whatever the map now
    says of it); ``footprint_clear(pose)`` True when the rover's footprint at the pose
    (3,) is off impassable ground."""

    def __init__(self, track: ForwardTrack, backout_m: float, max_m: float, beyond_m: float,
                 clear: Callable[[np.ndarray], bool], on_map: Callable[[np.ndarray], bool],
                 footprint_clear: Callable[[np.ndarray], bool]) -> None:
        self.track = track
        self.backout_m = backout_m
        self.max_m = max_m
        self.beyond_m = beyond_m
        self._clear = clear
        self._on_map = on_map
        self._footprint_clear = footprint_clear

    def to_distance(self, here: np.ndarray) -> np.ndarray | None:
        """A path (N, 3) from ``here`` back ``backout_m`` along the track, or straight
        back when the track is shorter than half of it; None when neither can be driven."""
        track = self._with_here(here)
        driven = driven_m(track)
        if driven[-1] >= self.backout_m / 2:
            n = int(np.searchsorted(driven, self.backout_m)) + 1
            return self._take(track, n)
        back = here[:2] - self.backout_m * np.array([math.cos(here[2]), math.sin(here[2])])
        s = np.linspace(0.0, 1.0, int(self.backout_m / BACKOUT_SPACING_M) + 1)[:, None]
        poses = np.c_[here[:2] + s * (back - here[:2]), np.full(len(s), here[2])]
        return poses if self._clear(poses) else None

    def to_clear(self, here: np.ndarray) -> np.ndarray | None:
        """A path (N, 3) from ``here`` back along the track to the newest pose whose
        footprint is clear, within ``max_m``, and ``beyond_m`` past it where the track
        goes on (the reverse drive's tracking error must not leave the footprint on the
        edge); None when there is none."""
        track = self._with_here(here)
        driven = driven_m(track)
        for i in range(1, len(track)):
            if driven[i] > self.max_m:
                break
            if self._footprint_clear(track[i]):
                n = int(np.searchsorted(driven, driven[i] + self.beyond_m)) + 1
                return self._take(track, min(n, len(track)))
        return None

    def _with_here(self, here: np.ndarray) -> np.ndarray:
        return np.vstack([np.asarray(here, dtype=np.float64)[None], self.track.newest_first()])

    def _take(self, track: np.ndarray, n: int) -> np.ndarray | None:
        """The first ``n`` poses of ``track`` (here first), thinned; they leave the track."""
        poses = thin(track[:n])
        if len(poses) < 2 or not self._on_map(poses):
            return None
        self.track.drop_newest(n - 1)
        return poses


class WaitRetry:
    """Retry a failed plan after ``retry_steps`` control steps; ``give_up_after``
    consecutive failures end the episode."""

    def __init__(self, retry_steps: int, give_up_after: int) -> None:
        self.retry_steps = retry_steps
        self.give_up_after = give_up_after
        self.failures = 0
        self.until = 0

    def fail(self, step: int) -> bool:
        """Count a failure at control ``step``; True when it is time to give up."""
        self.failures += 1
        self.until = step + self.retry_steps
        return self.failures >= self.give_up_after

    def succeeded(self) -> None:
        self.failures = 0

    def due(self, step: int) -> bool:
        return step >= self.until
