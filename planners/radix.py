"""Monotone radix queue on 31-bit keys, for the grid A* (Ahuja et al., 1990).

A queue is ``(buckets int64[33, cap], counts int64[33])`` and the last key popped. An
entry is ``key << 32 | item`` (key < 2**31, item < 2**32) in one int64. Bucket 0 holds
the entries whose key equals the last popped key; bucket ``b`` those whose key first
differs from it in bit ``b - 1``. A pop takes from bucket 0 and, when it is empty,
empties the first non-empty bucket into the lower ones around its smallest key: each
entry moves at most 32 times, usually a few, instead of the ``log4(n)`` cache misses of
a heap's sift. Keys may not be smaller than the last popped key (A* with a consistent
heuristic pops non-decreasing f; callers clamp rounding noise up to it). Entries with
equal keys pop last in, first out. Every bucket holds at most all the entries, so a
capacity ``cap`` of at least the queue's size never overflows: callers check
``size < cap`` before a push and call :func:`radix_grow` when it is full.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import leading_zeros

_LOW = 0xFFFFFFFF


@njit(cache=True)
def radix_new(capacity: int) -> tuple[np.ndarray, np.ndarray]:
    """Empty queue arrays of ``capacity`` entries per bucket."""
    return np.empty((33, max(capacity, 16)), dtype=np.int64), np.zeros(33, dtype=np.int64)


@njit(cache=True)
def radix_grow(buckets: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """A copy of ``buckets`` with twice the capacity."""
    out = np.empty((33, 2 * buckets.shape[1]), dtype=np.int64)
    for b in range(33):
        out[b, :counts[b]] = buckets[b, :counts[b]]
    return out


@njit(cache=True, inline="always")
def _bucket(key: int, last: int) -> int:
    return 32 - leading_zeros(np.uint32(key ^ last))


@njit(cache=True, inline="always")
def radix_push(buckets: np.ndarray, counts: np.ndarray, last: int, key: int,
               item: int) -> None:
    """Insert ``(key, item)``, ``key >= last``."""
    b = _bucket(key, last)
    buckets[b, counts[b]] = key << 32 | item
    counts[b] += 1


@njit(cache=True, inline="always")
def radix_pop(buckets: np.ndarray, counts: np.ndarray, last: int) -> tuple[int, int]:
    """Remove an entry with the smallest key (the queue must not be empty); returns
    ``(item, key)``, the key being the new ``last``."""
    if counts[0] == 0:
        i = 1
        while counts[i] == 0:
            i += 1
        n = counts[i]
        low = buckets[i, 0] >> 32
        for k in range(1, n):
            low = min(low, buckets[i, k] >> 32)
        last = low
        for k in range(n):
            e = buckets[i, k]
            b = _bucket(e >> 32, last)
            buckets[b, counts[b]] = e
            counts[b] += 1
        counts[i] = 0
    counts[0] -= 1
    return buckets[0, counts[0]] & _LOW, last
