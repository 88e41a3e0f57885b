"""What an episode record keeps for its replay on the results board (:mod:`marstta.board`).

:class:`EpisodeTrace` watches a rollout and returns compact record fields:

* ``trace``: channels every ``every`` control steps (and at the last step), each a list
  rounded to the resolution in :data:`CHANNELS` (float32 precision or coarser): ``step``,
  ``x``, ``y`` (m), ``speed`` (forward, m/s, negative reversing), ``slip`` (driven
  wheels' mean), ``sinkage`` (m, mean of the wheels), ``roll``, ``pitch`` (rad),
  ``cross_track`` (m from the followed path, None without one).
* ``plans``: each path the agent adopted (its ``path`` attribute changed identity),
  ``{"step": k, "poses": [[x, y, yaw], ...]}`` decimated to :data:`PLAN_SPACING_M` with
  every cusp kept; back-out paths are among them (match ``replan_events`` by step).
* ``collision_steps``: the steps at which the collision count grew.
* ``terrain``: the generated terrain's ``seed``, ``difficulty`` and ``sha256`` (of its
  height and labels, as :meth:`marstta.envs.Terrain.save` writes it), so that the board
  regenerates the map and can tell when it is not the episode's.
* ``perceived_map`` (Navcam perception only): the rover's map at the end, every
  ``stride``-th cell (:data:`PERCEIVED_MAP_RESOLUTION_M`), ``cost`` as uint8 (cost x
  254, 255 unseen: no elevation) and ``label`` (uint8 class ids), each zlib-compressed
  and base64.
"""

from __future__ import annotations

import base64
import hashlib
import math
import zlib
from typing import Any

import numpy as np

from marstta.core.grid import COST, ELEVATION, LABEL
from marstta.nav.pursuit import split_at_cusps

#: Channels of ``trace`` and the decimals each is rounded to (1 mm, 1 mm/s, 1e-4 rad ...).
CHANNELS = {"x": 3, "y": 3, "speed": 3, "slip": 3, "sinkage": 4, "roll": 4, "pitch": 4,
            "cross_track": 3}
#: Spacing (m) of the stored poses of an adopted plan; cusps and ends are always kept.
PLAN_SPACING_M = 0.25
#: Cell size (m) of the stored perceived map, at least the map's own.
PERCEIVED_MAP_RESOLUTION_M = 0.2
#: The uint8 code of an unknown cost in ``perceived_map``.
UNKNOWN_COST_CODE = 255


def decimate_path(poses: np.ndarray, spacing_m: float = PLAN_SPACING_M) -> np.ndarray:
    """(M, 3) float64 subset of (N, 3) ``poses``: about one pose per ``spacing_m`` of
    arc length, the ends and every cusp (change of driving direction) kept."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if len(poses) < 3:
        return poses
    keep = np.zeros(len(poses), dtype=bool)
    start = 0
    for leg, _direction in split_at_cusps(poses):
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(leg[:, :2], axis=0).T))]
        bins = np.floor(s / spacing_m)
        keep[start + np.flatnonzero(np.r_[True, np.diff(bins) > 0])] = True
        keep[start + len(leg) - 1] = True
        start += len(leg) - 1
    return poses[keep]


def pack_uint8(values: np.ndarray) -> str:
    """A uint8 array's bytes (row-major), zlib-compressed, as base64 text."""
    return base64.b64encode(zlib.compress(np.ascontiguousarray(values, np.uint8).tobytes(), 9)
                            ).decode("ascii")


def unpack_uint8(text: str, shape: tuple[int, int]) -> np.ndarray:
    """The (rows, cols) uint8 array of :func:`pack_uint8`; ``ValueError`` if it is not one."""
    try:
        raw = zlib.decompress(base64.b64decode(text, validate=True))
    except (ValueError, zlib.error) as exc:
        raise ValueError(f"not a packed uint8 map: {exc}") from None
    if len(raw) != shape[0] * shape[1]:
        raise ValueError(f"packed map holds {len(raw)} bytes, not {shape[0]} x {shape[1]}")
    return np.frombuffer(raw, np.uint8).reshape(shape)


def perceived_map(grid: Any) -> dict[str, Any]:
    """``perceived_map`` of a :class:`~marstta.core.grid.GridMap` with a ``cost`` layer
    (and ``label`` when it has one): every ``stride``-th cell, packed as uint8."""
    stride = max(1, int(round(PERCEIVED_MAP_RESOLUTION_M / grid.resolution)))
    cost = np.asarray(grid[COST], dtype=np.float64)[::stride, ::stride]
    known = np.isfinite(cost)
    if ELEVATION in grid:  # unseen cells have no elevation (their cost is the analysis')
        known &= np.isfinite(grid[ELEVATION][::stride, ::stride])
    code = np.where(known, np.round(np.clip(cost, 0.0, 1.0) * 254.0),
                    UNKNOWN_COST_CODE).astype(np.uint8)
    out = {"resolution": grid.resolution * stride, "origin": [float(v) for v in grid.origin],
           "shape": list(code.shape), "cost": pack_uint8(code), "label": None}
    if LABEL in grid:
        out["label"] = pack_uint8(grid[LABEL][::stride, ::stride])
    return out


def terrain_digest(terrain: Any) -> str:
    """SHA-256 (hex) of a terrain's height and labels, the bytes its saved file hashes."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(terrain.height).tobytes())
    h.update(np.ascontiguousarray(terrain.labels).tobytes())
    return h.hexdigest()


class EpisodeTrace:
    """Collects the replay fields of one episode: :meth:`add` after the reset (step 0)
    and after every step, then :meth:`fields`."""

    def __init__(self, every: int) -> None:
        self.every = int(every)
        self._channels: dict[str, list] = {"step": [], **{name: [] for name in CHANNELS}}
        self._plans: list[dict[str, Any]] = []
        self._path: Any = None  # the agent's path last seen (held: identity is compared)
        self._collisions = 0
        self._collision_steps: list[int] = []
        self._last: tuple | None = None

    def add(self, step: int, obs: dict, info: dict, agent: Any) -> None:
        """Step ``step`` (0 after the reset) ended with ``obs`` and ``info``; ``agent``'s
        ``path`` and ``cross_track_m`` are read when it has them."""
        path = getattr(agent, "path", None)
        if path is not None and path is not self._path:
            self._plans.append({"step": step, "poses": np.round(decimate_path(path), 3).tolist()})
        self._path = path
        if int(info["collisions"]) > self._collisions:
            self._collision_steps.append(step)
        self._collisions = int(info["collisions"])
        self._last = (step, obs, info, agent)
        if step % self.every == 0:
            self._sample(step, obs, info, agent)

    def _sample(self, step: int, obs: dict, info: dict, agent: Any) -> None:
        s = obs["state"]
        cross = getattr(agent, "cross_track_m", None)
        values = {"x": s[0], "y": s[1], "speed": s[7], "slip": info["slip"],
                  "sinkage": info["sinkage"], "roll": s[3], "pitch": s[4], "cross_track": cross}
        self._channels["step"].append(int(step))
        for name, decimals in CHANNELS.items():
            v = values[name]
            ok = v is not None and math.isfinite(float(v))
            self._channels[name].append(round(float(v), decimals) if ok else None)

    def fields(self, env: Any) -> dict[str, Any]:
        """The record fields (module docstring) of the episode in ``env`` (its unwrapped
        MarsTTA-v0, after the last step)."""
        if self._last is not None and self._channels["step"][-1:] != [self._last[0]]:
            self._sample(*self._last)
        terrain = env.terrain
        out: dict[str, Any] = {
            "trace": {"every": self.every, "dt_s": float(env.config.control_dt_s),
                      **self._channels},
            "plans": self._plans,
            "collision_steps": self._collision_steps,
            "terrain": {"seed": terrain.seed, "difficulty": terrain.params.get("difficulty"),
                        "sha256": terrain_digest(terrain)},
        }
        if env.config.perception == "navcam":
            out["perceived_map"] = perceived_map(env.perception.grid)
        return out
