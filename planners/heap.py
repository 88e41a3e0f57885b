"""Four-ary min-heap on flat arrays, for the numba searches.

A heap is ``(keys float64[cap], items int64[cap], size)`` from :func:`heap_new` (the
hybrid search and the Dijkstra heuristic; the grid A* uses :mod:`.radix`). Four
children per node halve the depth of a binary heap and share a cache line, which makes
a pop about three times cheaper than a binary heap's at the sizes the searches reach.
:func:`heap_push` needs a free slot: callers check ``size < keys.shape[0]`` and call
:func:`heap_grow` when it is full (returning arrays from the hot push would cost
reference counting on every call). Duplicate items are allowed: the searches use lazy
deletion and skip stale entries when they pop them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def heap_new(capacity: int) -> tuple[np.ndarray, np.ndarray]:
    """Empty heap arrays of ``capacity`` entries."""
    cap = max(capacity, 16)
    return np.empty(cap, dtype=np.float64), np.empty(cap, dtype=np.int64)


@njit(cache=True)
def heap_grow(keys: np.ndarray, items: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Copies of the heap arrays (any dtypes) with twice the capacity."""
    return np.concatenate((keys, keys)), np.concatenate((items, items))


@njit(cache=True, inline="always")
def heap_push(keys: np.ndarray, items: np.ndarray, size: int, key: float, item: int) -> int:
    """Insert ``(key, item)`` (``size`` must be < capacity); returns the new size."""
    i = size
    while i > 0:
        parent = (i - 1) >> 2
        if keys[parent] <= key:
            break
        keys[i] = keys[parent]
        items[i] = items[parent]
        i = parent
    keys[i] = key
    items[i] = item
    return size + 1


@njit(cache=True, inline="always")
def heap_pop(keys: np.ndarray, items: np.ndarray, size: int) -> tuple[float, int, int]:
    """Remove the smallest entry; returns ``(key, item, size)``. ``size`` must be > 0."""
    top_key, top_item = keys[0], items[0]
    size -= 1
    if size > 0:
        key, item = keys[size], items[size]
        i = 0
        while True:
            first = 4 * i + 1
            if first >= size:
                break
            child, child_key = first, keys[first]
            for j in range(first + 1, min(first + 4, size)):
                if keys[j] < child_key:
                    child, child_key = j, keys[j]
            if child_key >= key:
                break
            keys[i] = child_key
            items[i] = items[child]
            i = child
        keys[i] = key
        items[i] = item
    return top_key, top_item, size
