"""Four-ary min-heap on one flat array, for the numba searches.

A heap is ``(entries float64[cap, 2], size)`` from :func:`heap_new`: row i holds a key
and its item (an integer, exact in a float64 below 2**53), side by side, so that the
four children of a node, read together by a pop, are 64 contiguous bytes (the hybrid
search and the Dijkstra heuristic; the grid A* uses :mod:`.radix`). Four children per
node halve the depth of a binary heap, which makes a pop about three times cheaper than
a binary heap's at the sizes the searches reach. :func:`heap_push` needs a free slot:
callers check ``size < entries.shape[0]`` and call :func:`heap_grow` when it is full
(returning arrays from the hot push would cost reference counting on every call).
Duplicate items are allowed: the searches use lazy deletion and skip stale entries
when they pop them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def heap_new(capacity: int) -> np.ndarray:
    """An empty heap's array of ``capacity`` entries."""
    return np.empty((max(capacity, 16), 2), dtype=np.float64)


@njit(cache=True)
def heap_grow(entries: np.ndarray) -> np.ndarray:
    """A copy of the heap's array with twice the capacity."""
    out = np.empty((2 * entries.shape[0], 2), dtype=np.float64)
    out[:entries.shape[0]] = entries
    return out


@njit(cache=True, inline="always")
def heap_push(entries: np.ndarray, size: int, key: float, item: int) -> int:
    """Insert ``(key, item)`` (``size`` must be < capacity); returns the new size."""
    i = size
    while i > 0:
        parent = (i - 1) >> 2
        if entries[parent, 0] <= key:
            break
        entries[i, 0] = entries[parent, 0]
        entries[i, 1] = entries[parent, 1]
        i = parent
    entries[i, 0] = key
    entries[i, 1] = item
    return size + 1


@njit(cache=True, inline="always")
def heap_pop(entries: np.ndarray, size: int) -> tuple[float, int, int]:
    """Remove the smallest entry; returns ``(key, item, size)``. ``size`` must be > 0."""
    top_key, top_item = entries[0, 0], int(entries[0, 1])
    size -= 1
    if size > 0:
        key, item = entries[size, 0], entries[size, 1]
        i = 0
        while True:
            first = 4 * i + 1
            if first >= size:
                break
            child, child_key = first, entries[first, 0]
            for j in range(first + 1, min(first + 4, size)):
                if entries[j, 0] < child_key:
                    child, child_key = j, entries[j, 0]
            if child_key >= key:
                break
            entries[i, 0] = child_key
            entries[i, 1] = entries[child, 1]
            i = child
        entries[i, 0] = key
        entries[i, 1] = item
    return top_key, top_item, size
