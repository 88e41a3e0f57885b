"""What an env step scores: collisions (from MuJoCo's contacts) and entrapment (from the
rover's motion over a window).

:class:`CollisionCounter` reads the contact list once per control step in one numba pass:
a *body* contact is the chassis or mast touching the ground; a *wheel impact* is a wheel
pushed by a face steeper than ``steep_face_deg`` (a rock or ridge wall, not the ground it
rolls on) with more than ``load_limit_n``. Each source counts once per contact episode: it
counts again only after ``debounce_s`` without contact.

:class:`EntrapmentWindow` keeps the last ``window`` control steps' travel, throttle and
wheel spin ratio in ring buffers.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from marstta.core.validation import non_negative, positive


@njit(cache=True)
def _scan_contacts(geom, normal_z, efc_address, dim, efc_force, pyramidal, ground,
                   wheel_of, is_body, steep_cos, load_limit, impact):
    """One pass over ``n`` contacts: sets ``impact[w]`` for wheels pushed by a steep face
    above ``load_limit`` (N); returns whether a body geom touches ``ground``.

    geom (n, 2) geom ids; normal_z (n,) z of each contact normal; efc_address, dim (n,);
    efc_force the constraint forces; pyramidal: the friction cone's kind (it sets how the
    normal force is stored: the sum of the pyramid's edges, or its first row);
    wheel_of (ngeom,) wheel index or -1; is_body (ngeom,) bool.
    """
    body = False
    for i in range(geom.shape[0]):
        g0, g1 = geom[i, 0], geom[i, 1]
        if g0 == ground:
            other = g1
        elif g1 == ground:
            other = g0
        else:
            continue
        if is_body[other]:
            body = True
            continue
        w = wheel_of[other]
        if w < 0 or abs(normal_z[i]) >= steep_cos or efc_address[i] < 0:
            continue
        a = efc_address[i]
        if pyramidal and dim[i] > 1:
            force = 0.0
            for k in range(2 * (dim[i] - 1)):
                force += efc_force[a + k]
        else:
            force = efc_force[a]
        if force > load_limit:
            impact[w] = True
    return body


class CollisionCounter:
    """Counts collisions of the rover with the ground geom ``ground_geom`` of ``model``
    (module docstring). ``wheel_geoms`` (n,) and ``body_geoms`` are geom ids."""

    def __init__(self, model: mujoco.MjModel, ground_geom: int, wheel_geoms: np.ndarray,
                 body_geoms: np.ndarray, load_limit_n: float, debounce_s: float,
                 steep_face_deg: float) -> None:
        non_negative("load_limit_n", load_limit_n)
        positive("debounce_s", debounce_s)
        positive("steep_face_deg", steep_face_deg)
        self._ground = int(ground_geom)
        self._wheel_of = np.full(model.ngeom, -1, np.int64)
        self._wheel_of[np.asarray(wheel_geoms)] = np.arange(len(wheel_geoms))
        self._is_body = np.zeros(model.ngeom, np.bool_)
        self._is_body[np.asarray(body_geoms)] = True
        self._pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._steep_cos = math.cos(math.radians(steep_face_deg))
        self._limit = float(load_limit_n)
        self._debounce = float(debounce_s)
        self._impact = np.zeros(len(wheel_geoms), np.bool_)
        self.reset()

    def reset(self) -> None:
        """No collision so far, none in progress. After :meth:`update`, ``count`` holds
        the collisions so far, ``body_contact`` whether a body geom touched the ground and
        ``impacts`` (n,) which wheels took an impact, in that scan."""
        self.count = 0
        self.body_contact = False
        self._impact[:] = False
        self._body_last = -np.inf
        self._impact_last = np.full(len(self._impact), -np.inf)

    def update(self, data: mujoco.MjData, time_s: float) -> int:
        """Scan ``data``'s contacts at ``time_s`` (s); returns the new collisions."""
        impact = self._impact
        impact[:] = False
        body = False
        if data.ncon:
            c = data.contact
            body = _scan_contacts(c.geom, c.frame[:, 2], c.efc_address, c.dim,
                                  data.efc_force, self._pyramidal, self._ground,
                                  self._wheel_of, self._is_body, self._steep_cos,
                                  self._limit, impact)
        self.body_contact = body
        gap = self._debounce
        new = int(body and time_s - self._body_last > gap)
        new += int(np.count_nonzero(impact & (time_s - self._impact_last > gap)))
        if body:
            self._body_last = time_s
        self._impact_last[impact] = time_s
        self.count += new
        return new

    @property
    def impacts(self) -> np.ndarray:
        return self._impact.copy()


class EntrapmentWindow:
    """The last ``window`` control steps of travel (m), throttle and spin ratio."""

    def __init__(self, window: int) -> None:
        if window < 1:
            raise ValueError(f"window must be at least 1 step, got {window}")
        self._rows = np.zeros((3, int(window)))
        self.reset()

    def reset(self) -> None:
        self._n = 0

    def push(self, travel_m: float, throttle: float, spin_ratio: float) -> None:
        rows = self._rows
        i = self._n % rows.shape[1]
        rows[0, i], rows[1, i], rows[2, i] = travel_m, throttle, spin_ratio
        self._n += 1

    def trapped(self, max_travel_m: float, min_throttle: float, min_spin: float) -> bool:
        """True once the window is full and over it the rover travelled less than
        ``max_travel_m`` at a mean throttle of at least ``min_throttle`` with its wheels at a
        mean spin ratio of at least ``min_spin``."""
        rows = self._rows
        if self._n < rows.shape[1]:
            return False
        return bool(rows[0].sum() < max_travel_m and rows[1].mean() >= min_throttle
                    and rows[2].mean() >= min_spin)
