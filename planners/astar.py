"""Classical A* (the paper's baseline, Figure 3(a)): 8-connected grid search.

A move of length ``d`` between neighbouring cells a and b costs
``d * (1 + cost_weight * (c_a + c_b) / 2)``, the same per-metre terrain cost as the
hybrid search; the heuristic is the octile distance of equation 14 (times the cheapest
per-metre cost on the map, 1 on a map with a cost-0 cell). There are no
kinematic constraints and the rover is a point: this is the baseline, not a safe plan.
Ties in f are broken towards larger g, which keeps the search narrow on open ground.
The open list is the monotone radix queue of :mod:`.radix` keyed on the float32 bits
of f less their ``_KEY_DROP_BITS`` lowest mantissa bits: f to a relative 2^-15 (under
1 mm for f in 32-64 m, below the tie-break term once g passes 10 m). Entries whose keys
agree pop last in, first out; the coarser keys leave the queue far fewer entries to
redistribute (the search runs in half the time, with path costs equal to those of the
full-precision keys within 0.01 % on the benchmark queries).
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np
from numba import njit

from marstta.core.grid import cell_to_world

from .costmap import CostMap
from .heuristics import octile
from .metrics import path_cost, path_length
from .params import PlannerParams
from .radix import radix_grow, radix_new, radix_pop, radix_push
from .result import NO_PATH, OK, STATUSES, TIMEOUT, PlanResult

_TIME_CHECK_EVERY = 4096
_TIE_BREAK = 1e-4  # float32 keys: large enough to order ties by g
_KEY_DROP_BITS = 8
_KEY_DIV = 1 << _KEY_DROP_BITS
QUEUE_CAPACITY = 1 << 14  # first entries per radix bucket (grown when full)


@njit(cache=True)
def search(cost: np.ndarray, start_r: int, start_c: int, goal_r: int, goal_c: int, res: float,
           cost_weight: float, min_per_m: float, max_expansions: int,
           max_time_s: float, queue_capacity: int) -> tuple[int, np.ndarray, int]:
    """Returns ``(status, cells, expansions)``; ``cells`` (N, 2) int64 (row, col) from start
    to goal, or to the expanded cell nearest the goal (octile) on timeout. The heuristic
    is the octile distance times ``min_per_m``, the cheapest per-metre cost of a move
    (``1 + cost_weight * min passable cost``), which keeps it consistent. ``max_time_s``
    counts from the start of the search (not the JIT compilation)."""
    with numba.objmode(t_start="float64"):
        t_start = time.perf_counter()
    rows, cols = cost.shape
    n = rows * cols
    # per cell, g and the cell's cost side by side (one cache miss reads both); g is
    # -inf once the cell is closed (or seen impassable): no separate closed flag. A cell
    # remembers the move that reached it (an index into dr, dc; 8: none)
    gcost = np.empty((n, 2), dtype=np.float32)
    flat = cost.reshape(-1)
    for q in range(n):
        gcost[q, 0] = np.inf
        gcost[q, 1] = flat[q]
    move = np.full(n, 8, dtype=np.uint8)
    buckets, counts = radix_new(queue_capacity)
    f32 = np.empty(1, dtype=np.float32)  # a key's float32 bits, read through a view
    bits = f32.view(np.uint32)
    s, t = start_r * cols + start_c, goal_r * cols + goal_c
    gcost[s, 0] = 0.0
    unit = res * min_per_m  # heuristic per cell of octile distance
    f32[0] = unit * octile(goal_r - start_r, goal_c - start_c)
    last = int(bits[0]) // _KEY_DIV
    radix_push(buckets, counts, last, last, s)
    size = 1
    dr = (-1, -1, -1, 0, 0, 1, 1, 1)
    dc = (-1, 0, 1, -1, 1, -1, 0, 1)
    sq2 = math.sqrt(2.0)
    expansions, status, best, best_h = 0, NO_PATH, s, np.inf
    done = False
    while not done:
        # grow between passes of the inner loop, which then reassigns no array (numba
        # keeps no reference counts inside it)
        if size + 9 > buckets.shape[1]:
            buckets = radix_grow(buckets, counts)
        done = True  # unless the inner loop stops for room
        while size > 0:
            if size + 9 > buckets.shape[1]:
                done = False
                break
            item, last = radix_pop(buckets, counts, last)
            size -= 1
            gi = float(gcost[item, 0])
            if gi == -np.inf:
                continue
            gcost[item, 0] = -np.inf
            expansions += 1
            if item == t:
                status, best = OK, t
                break
            r, c = item // cols, item % cols
            h = octile(goal_r - r, goal_c - c)
            if h < best_h:
                best_h, best = h, item
            if expansions >= max_expansions:
                status = TIMEOUT
                break
            if expansions % _TIME_CHECK_EVERY == 0:
                with numba.objmode(now="float64"):
                    now = time.perf_counter()
                if now - t_start > max_time_s:
                    status = TIMEOUT
                    break
            ci = gcost[item, 1]
            for k in range(8):
                nr, nc = r + dr[k], c + dc[k]
                if nr < 0 or nc < 0 or nr >= rows or nc >= cols:
                    continue
                j = nr * cols + nc
                gj = gcost[j, 0]
                if gj == -np.inf:  # closed: its cost need not be read
                    continue
                cn = gcost[j, 1]
                if cn >= 1.0:
                    # never open: close it so that no neighbour reads it again
                    gcost[j, 0] = -np.inf
                    continue
                d = res * (sq2 if dr[k] != 0 and dc[k] != 0 else 1.0)
                ng = gi + d * (1.0 + cost_weight * 0.5 * (ci + cn))
                if ng < gj:
                    gcost[j, 0] = ng
                    move[j] = k
                    hn = unit * octile(goal_r - nr, goal_c - nc)
                    # non-negative float32 keys order as their bits; the tie-break can put
                    # a key a rounding below the last popped one: it pops next either way
                    f32[0] = ng + hn - _TIE_BREAK * ng
                    radix_push(buckets, counts, last, max(int(bits[0]) // _KEY_DIV, last), j)
                    size += 1
    length = 1
    k = best
    while move[k] < 8:
        k -= dr[move[k]] * cols + dc[move[k]]
        length += 1
    cells = np.empty((length, 2), dtype=np.int64)
    k = best
    for i in range(length - 1, -1, -1):
        cells[i, 0], cells[i, 1] = k // cols, k % cols
        if i > 0:
            k -= dr[move[k]] * cols + dc[move[k]]
    return status, cells, expansions


def plan_astar(cm: CostMap, start: np.ndarray, goal: np.ndarray, has_goal_yaw: bool,
               params: PlannerParams) -> PlanResult:
    """Classical A* from the start's cell to the goal's cell. Poses: the start pose, the
    centres of the cells after the start cell with the last replaced by the goal point;
    yaw is the direction of travel (the start yaw first, the goal yaw last when given)."""
    t0 = time.perf_counter()
    res, (ox, oy) = cm.resolution, cm.origin
    sc, sr = int((start[0] - ox) / res), int((start[1] - oy) / res)
    gc, gr = int((goal[0] - ox) / res), int((goal[1] - oy) / res)
    min_per_m = 1.0 + params.cost_weight * cm.min_passable_cost
    status, cells, expansions = search(cm.cost, sr, sc, gr, gc, res, params.cost_weight,
                                       min_per_m, params.max_expansions, params.max_time_s,
                                       QUEUE_CAPACITY)
    info = {"search_s": time.perf_counter() - t0}
    if status == NO_PATH:
        return PlanResult("no_path", np.zeros((0, 3)), 0.0, 0.0, expansions,
                          time.perf_counter() - t0, "astar",
                          "no 8-connected path of passable cells", info)
    xy = cell_to_world(cells[1:], res, cm.origin)
    xy = np.concatenate([start[None, :2], xy])
    if status == OK:
        if cells.shape[0] > 1:
            xy[-1] = goal[:2]  # the goal point lies in the last cell: end exactly on it
        else:
            xy = np.concatenate([xy, goal[None, :2]])
    d = np.diff(xy, axis=0)
    yaw = np.empty(xy.shape[0])
    yaw[0] = start[2]
    yaw[1:] = np.arctan2(d[:, 1], d[:, 0])
    if status == OK and has_goal_yaw:
        yaw[-1] = goal[2]
    poses = np.column_stack([xy, yaw])
    message = "" if status == OK else "time or expansion limit reached: best partial path"
    return PlanResult(STATUSES[status], poses, path_length(poses),
                      path_cost(poses, cm.cost, res, cm.origin), expansions,
                      time.perf_counter() - t0, "astar", message, info)
