"""Hybrid A* search on a TTA-GEP cost map (paper section 3.4, equations 13-17).

States are continuous poses (x, y, yaw); the closed set bins them into square cells of
``bin_size_m`` and ``num_headings`` heading bins (an index paged by tiles of bins, filled
as the search reaches them: never a dense x * y * heading array). A node keeps the best
continuous pose that reached its bin. Children are the arcs of :mod:`.motion` (forward;
also backward with ``allow_reverse``); an edge costs (equation 15)

    g(child) = g(parent) + r * sum_i ds * (1 + cost_weight * C_GEP(cell_i))
               + steer_weight * |phi| + steer_change_weight * |phi - phi_parent|
               + gear_change_weight * [direction != direction_parent]

over the cells under the arc, where ``steer_weight * |phi|`` is equation 17 (steering
beyond theta_ma does not exist among the primitives: its cost is infinite),
``r = reverse_weight`` on a reverse arc and 1 forward, and the last term is paid by a child
whose direction (forward / reverse) differs from its parent's primitive's (the root has
none: the first leg is free; forward-only it is never paid). The heuristic bounds the
two parts of g apart and adds them: ``max(octile (eq. 14), grid Dijkstra)`` for the
terrain part, and for the steering part the cheapest steering cost per radian
(``PlannerParams.steer_cost_per_rad``) times a lower bound on the turning any forward
path to the goal needs (:func:`.heuristics.turn_bound`; without it the search fans out
over every heading near a start that faces away from the goal; with ``allow_reverse``
only the net turn to a goal yaw, :func:`.heuristics.heading_bound`). Every
``analytic_every`` expansions near the goal an analytic shot is scored with these same
costs and queued as a goal candidate: it wins only if nothing in the open list can beat
it. Forward-only the shot is the shortest Dubins path; with ``allow_reverse`` it is the
Reeds-Shepp (or Dubins) path cheapest by reverse-weighted length, steering per metre of
arc and gear changes (:func:`.reeds_shepp.rs_cheapest`, the first cusp counted against
the node's own direction), then scored per sample like a primitive (:func:`score_path`).
Output poses carry the vehicle's heading on reverse legs too, and every cusp is an
output pose; ``info["cusps"]`` counts the changes of direction, ``info["reverse_m"]``
the metres driven backward.
"""

from __future__ import annotations

import functools
import math
import time

import numba
import numpy as np
from numba import njit

from .costmap import CostMap
from .dubins import dubins_shortest
from .footprint import Footprint, SpanTable, disc_cover, footprint_collides, span_table
from .heap import heap_grow, heap_new, heap_pop, heap_push
from .heuristics import angle_between, heading_bound, octile, turn_bound
from .metrics import path_cost, path_length
from .motion import Primitives, build_primitives
from .params import PlannerParams
from .reeds_shepp import (
    dubins_segments,
    leg_end,
    rs_cheapest,
    segments_samples,
    segments_walker,
    walk_segments,
)
from .result import NO_PATH, OK, STATUSES, TIMEOUT, PlanResult
from .search_types import Heuristic, MapGrid, Motion, Query, SearchOutcome, SearchSettings

_TILE_BITS = 3  # the closed set pages tiles of 8 x 8 bins (all headings)
_TILE = 1 << _TILE_BITS
_TILE_MASK = _TILE - 1
_TIME_CHECK_EVERY = 1024
_SHOT_STRIDE = 16  # analytic shots: checked poses skipped by the first collision pass
# first sizes of the node and heap arrays and of the page pool (grown when full)
NODE_CAPACITY = 1 << 17
PAGE_CAPACITY = 256
_EPS = 1e-9


@njit(cache=True, inline="always")
def _bin_slot(pages: np.ndarray, bx: int, by: int, heading: int, tiles_x: int,
              n_headings: int) -> int:
    """Index in ``pool`` of the bin (bx, by, heading), or -1 when its tile has no page."""
    page = pages[(by >> _TILE_BITS) * tiles_x + (bx >> _TILE_BITS)]
    if page < 0:
        return -1
    local = (by & _TILE_MASK) << _TILE_BITS | (bx & _TILE_MASK)
    return (page * (_TILE * _TILE) + local) * n_headings + heading


@njit(cache=True, inline="always")
def _new_page(pages: np.ndarray, pool: np.ndarray, n_pages: int, bx: int, by: int,
              tiles_x: int, n_headings: int) -> None:
    """Give the tile of bin (bx, by) page ``n_pages``, its entries -1 (the caller keeps
    ``pool`` large enough)."""
    pages[(by >> _TILE_BITS) * tiles_x + (bx >> _TILE_BITS)] = n_pages
    size = _TILE * _TILE * n_headings
    pool[n_pages * size:(n_pages + 1) * size] = -1


@njit(cache=True)
def _grow_pool(pool: np.ndarray, n_pages: int, n_headings: int) -> np.ndarray:
    """A pool with twice the entries holding the first ``n_pages`` pages of ``pool``."""
    grown = np.empty(2 * pool.shape[0], dtype=pool.dtype)
    used = n_pages * _TILE * _TILE * n_headings
    grown[:used] = pool[:used]
    return grown


@njit(cache=True)
def _grow(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` with twice the rows."""
    out = np.empty((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype)
    out[:a.shape[0]] = a
    return out


@njit(cache=True, inline="always")
def _heuristic(x: float, y: float, yaw: float, q: Query, res: float, ox: float,
               oy: float, hdist: np.ndarray, hblock: int, hcell: float,
               turn_cost: float, forward_only: bool) -> float:
    """``max(octile, grid Dijkstra)`` for the terrain part of g plus ``turn_cost``
    (per radian) times :func:`turn_bound` for its steering part (:func:`heading_bound`
    unless ``forward_only``), toward the goal of ``q``; ``hdist``, ``hblock``, ``hcell``
    those of :class:`.search_types.Heuristic`."""
    i = int((y - oy) / res) // hblock
    j = int((x - ox) / res) // hblock
    d = hdist[i, j]
    if not np.isfinite(d):
        return np.inf
    gx, gy = q.goal_x, q.goal_y
    h = max(octile(x - gx, y - gy), d - hcell)
    if turn_cost > 0.0:
        if forward_only:
            h += turn_cost * turn_bound(x, y, yaw, gx, gy, q.goal_yaw, q.has_goal_yaw,
                                        q.tol_pos, q.tol_yaw)
        else:
            h += turn_cost * heading_bound(yaw, q.goal_yaw, q.has_goal_yaw, q.tol_yaw)
    return h


@njit(cache=True, _nrt=False)
def _collides(x: float, y: float, yaw: float, res: float, ox: float, oy: float,
              fp: Footprint) -> bool:
    """:func:`footprint_collides`, compiled without numba's reference counting
    (``_nrt=False``: it allocates nothing), so that a call costs no atomic increments of
    the arrays in ``fp``."""
    return footprint_collides(x, y, yaw, res, ox, oy, fp)


@njit(cache=True, inline="always")
def _cell_cost(x: float, y: float, cost: np.ndarray, res: float, ox: float, oy: float) -> float:
    """GEP cost of the cell under (x, y); 1 (impassable) outside the map."""
    u, v = (x - ox) / res, (y - oy) / res
    if u < 0.0 or v < 0.0 or u >= cost.shape[1] or v >= cost.shape[0]:
        return 1.0
    return cost[int(v), int(u)]


@njit(cache=True)
def score_path(x: float, y: float, yaw: float, steer_parent: float, dir_parent: float,
               kinds, lengths, rho: float, max_steer: float, step: float, sample_ds: float,
               check_every: int, cost: np.ndarray, res: float, ox: float, oy: float,
               fp: Footprint, rev_cost: np.ndarray, fp_rev: Footprint, cost_weight: float,
               steer_weight: float, steer_change_weight: float, reverse_weight: float,
               gear_weight: float, budget: float) -> tuple[bool, float]:
    """Cost of the segment path (:mod:`.reeds_shepp`) from (x, y, yaw), scored like the
    search's primitives: per segment the steering of equation 17 per primitive length of
    arc and its change, ``gear_weight`` per change of direction (the first against
    ``dir_parent``, 0 at the root), and per sample ``ds (1 + cost_weight C_GEP)``, times
    ``reverse_weight`` on reverse legs. Each leg is sampled evenly (the samples of
    :func:`.reeds_shepp.segments_samples`; the footprint at every ``check_every``-th and
    at the leg's end, so at every cusp). Reverse legs read ``rev_cost`` with ``fp_rev``
    (the ground the rover may back over: ``cost`` with more cells impassable), forward
    ones ``cost`` with ``fp``. Returns ``(ok, cost)``; ``ok`` is false when it
    collides, crosses an impassable cell or costs more than ``budget``."""
    acc = 0.0
    prev, d = steer_parent, dir_parent
    weighted = 0.0  # metres, reverse ones times reverse_weight: a lower bound of the sweep
    for k in range(5):
        seg = lengths[k]
        if seg == 0.0:
            continue
        a = abs(seg)
        phi = kinds[k] * max_steer
        acc += steer_weight * abs(phi) * a / step + steer_change_weight * abs(phi - prev)
        prev = phi
        sd = 1.0 if seg > 0.0 else -1.0
        if sd * d < 0.0:
            acc += gear_weight
        d = sd
        weighted += a if seg > 0.0 else a * reverse_weight
    if acc + weighted > budget:
        return False, 0.0
    walker = segments_walker(x, y, yaw, kinds, lengths, rho)
    # every _SHOT_STRIDE-th checked pose first: a shot that collides mostly does so over
    # several checks, and then the poses between them need not be walked
    stride = check_every * _SHOT_STRIDE
    s0, k = 0.0, 0
    while k < 5:
        k, total, sd = leg_end(lengths, k)
        if total == 0.0 and s0 > 0.0:
            break  # (a path of length 0 is one leg: its start pose is checked)
        scale = reverse_weight if sd < 0.0 else 1.0
        ground, leg_fp = (rev_cost, fp_rev) if sd < 0.0 else (cost, fp)
        n = max(1, int(math.ceil(total / sample_ds)))
        ds = total / n
        for i in range(stride, n, stride):
            px, py, pyaw = walk_segments(walker, s0 + total * i / n)
            if (_cell_cost(px, py, ground, res, ox, oy) >= 1.0
                    or _collides(px, py, pyaw, res, ox, oy, leg_fp)):
                return False, 0.0
        for i in range(1, n + 1):
            px, py, pyaw = walk_segments(walker, s0 + total * i / n)
            c = _cell_cost(px, py, ground, res, ox, oy)
            if c >= 1.0:
                return False, 0.0
            acc += ds * (1.0 + cost_weight * c) * scale
            if acc > budget:
                return False, 0.0
            if ((i == n or (i % check_every == 0 and i % stride != 0))
                    and _collides(px, py, pyaw, res, ox, oy, leg_fp)):
                return False, 0.0
        s0 += total
    return True, acc


@njit(cache=True)
def score_shot(x: float, y: float, yaw: float, steer_parent: float, gx: float, gy: float,
               gyaw: float, rho: float, max_steer: float, step: float, sample_ds: float,
               check_every: int, cost: np.ndarray, res: float, ox: float, oy: float,
               fp: Footprint, cost_weight: float, steer_weight: float,
               steer_change_weight: float, budget: float):
    """Cost of the shortest Dubins path from (x, y, yaw) to the goal (the forward-only
    shot), by :func:`score_path`. Returns ``(ok, cost, kinds, lengths)`` (its segments);
    ``ok`` is false when it collides, crosses an impassable cell or costs more than
    ``budget``."""
    w, l0, l1, l2 = dubins_shortest(x, y, yaw, gx, gy, gyaw, rho)
    kinds, lengths = dubins_segments(max(w, 0), l0, l1, l2)
    if w < 0:
        return False, 0.0, kinds, lengths
    ok, acc = score_path(x, y, yaw, steer_parent, 0.0, kinds, lengths, rho, max_steer, step,
                         sample_ds, check_every, cost, res, ox, oy, fp, cost, fp, cost_weight,
                         steer_weight, steer_change_weight, 1.0, 0.0, budget)
    return ok, acc, kinds, lengths


@njit(cache=True)
def reverse_shot(x: float, y: float, yaw: float, steer_parent: float, dir_parent: float,
                 q: Query, motion: Motion, grid: MapGrid, fp: Footprint, fp_rev: Footprint,
                 s: SearchSettings, budget: float):
    """The shot when the rover may reverse: the Reeds-Shepp (or Dubins) path from
    (x, y, yaw) to the goal of ``q`` cheapest by :func:`.reeds_shepp.segments_cost`
    (reverse metres times ``reverse_weight``, steering of equation 17 per metre of arc,
    ``gear_change_weight`` per cusp counted from ``dir_parent``), scored by
    :func:`score_path`. Without a goal yaw the shot ends facing away from (x, y) when the
    goal lies ahead of the node, facing it (reversing in) when it lies behind. Returns
    ``(ok, cost, kinds, lengths)``."""
    curve = s.steer_weight * s.max_steer / motion.step
    gx, gy = q.goal_x, q.goal_y
    target = q.goal_yaw
    if not q.has_goal_yaw:
        target = math.atan2(gy - y, gx - x)
        if math.cos(target - yaw) < 0.0:  # the goal lies behind: reverse into it
            target += math.pi
    ok, kinds, lengths = rs_cheapest(x, y, yaw, gx, gy, target, s.rho, s.reverse_weight,
                                     s.gear_change_weight, curve, dir_parent, True)
    if not ok:
        return False, 0.0, kinds, lengths
    ok, acc = score_path(x, y, yaw, steer_parent, dir_parent, kinds, lengths, s.rho,
                         s.max_steer, motion.step, motion.sample_ds, motion.check_every,
                         grid.cost, grid.res, grid.ox, grid.oy, fp, grid.rev_cost, fp_rev,
                         s.cost_weight,
                         s.steer_weight, s.steer_change_weight, s.reverse_weight,
                         s.gear_change_weight, budget)
    return ok, acc, kinds, lengths


@njit(cache=True)
def search(q: Query, motion: Motion, grid: MapGrid, fp: Footprint, fp_rev: Footprint,
           heur: Heuristic, s: SearchSettings) -> SearchOutcome:
    """The search loop. The path is the chain of parents of ``end_node`` (primitive
    ``node_prim`` from its parent) followed by the analytic shot when ``shot`` (segments
    ``shot_kinds``, ``shot_lengths``: a Dubins path, or with ``s.allow_reverse`` a
    Reeds-Shepp one).
    On timeout ``end_node`` is the expanded node closest to the goal by the heuristic.
    ``s.max_time_s`` counts from the loop's start (not the JIT compilation).

    A node is one row of ``nodes`` (x, y, yaw in [0, 2 pi), g, f) and of ``links``
    (parent, primitive), so that a pop or an update touches one cache line of each.
    The bins index nodes through pages: a tile of 8 x 8 bins gets a page of
    ``64 * n_headings`` node indices in ``pool`` the first time a node lands in it, so
    memory follows the explored area and the children of a node, in the same or a
    neighbouring tile, are looked up without hashing and mostly in cache."""
    with numba.objmode(t_start="float64"):
        t_start = time.perf_counter()
    # the fields the loop reads, as locals: arrays read here once make no reference
    # counts in the loop
    sx, sy, syaw = q.x, q.y, q.yaw
    gx, gy, gyaw, has_gyaw = q.goal_x, q.goal_y, q.goal_yaw, q.has_goal_yaw
    prim_samples, prim_check, prim_steer = motion.samples, motion.check, motion.steer
    prim_steer_cost, prim_dir = motion.steer_cost, motion.direction
    step, sample_ds = motion.step, motion.sample_ds
    cost, res, ox, oy = grid.cost, grid.res, grid.ox, grid.oy
    radius, free_rad, fblock = fp.radius, fp.obstacles.free_radius_m, fp.obstacles.block
    rev_cost, rev_free_rad = grid.rev_cost, fp_rev.obstacles.free_radius_m
    hdist, hblock, hcell, h_weight = heur.dist, heur.block, heur.cell_m, heur.weight
    n_headings, cost_weight = s.n_headings, s.cost_weight
    steer_change_weight, gear_weight = s.steer_change_weight, s.gear_change_weight
    n_prims, n_samples = prim_samples.shape[0], prim_samples.shape[1]
    rows, cols = cost.shape
    inv_res, inv_bin = 1.0 / res, 1.0 / s.bin_size
    prim_cells = prim_samples[:, :, :2] * inv_res  # sample offsets in cells
    reach = 1.0 + step * inv_res  # cells: no sample lies farther from its parent
    two_pi = 2.0 * math.pi
    cap = s.node_capacity  # rows, and pages below: np.empty, touched only as used
    nodes = np.empty((cap, 5))
    links = np.empty((cap, 2), dtype=np.int64)
    nclosed = np.empty(cap, dtype=np.bool_)
    bins_x = int(cost.shape[1] * res / s.bin_size) + 1
    bins_y = int(cost.shape[0] * res / s.bin_size) + 1
    tiles_x = (bins_x + _TILE - 1) >> _TILE_BITS
    pages = np.full(tiles_x * ((bins_y + _TILE - 1) >> _TILE_BITS), -1, dtype=np.int32)
    pool = np.empty(s.page_capacity * _TILE * _TILE * n_headings, dtype=np.int32)
    n_pages = 0
    heap = heap_new(cap)
    size = 0
    dyaw_bin = two_pi / n_headings

    h0 = h_weight * _heuristic(sx, sy, syaw, q, res, ox, oy, hdist, hblock, hcell,
                               heur.turn_cost, heur.forward_only)
    if not np.isfinite(h0):
        e, ei = np.empty(0), np.empty(0, dtype=np.int64)
        return SearchOutcome(NO_PATH, -1, False, np.zeros(5, dtype=np.int64), np.zeros(5), 0,
                             e, e, e, ei, ei)
    nodes[0, 0], nodes[0, 1], nodes[0, 2], nodes[0, 3], nodes[0, 4] = sx, sy, syaw, 0.0, h0
    links[0, 0], links[0, 1] = -1, -1
    nclosed[0] = False
    n_nodes = 1
    bx, by = int((sx - ox) * inv_bin), int((sy - oy) * inv_bin)
    _new_page(pages, pool, n_pages, bx, by, tiles_x, n_headings)
    n_pages += 1
    pool[_bin_slot(pages, bx, by, int(round((syaw % two_pi) / dyaw_bin)) % n_headings,
                   tiles_x, n_headings)] = 0
    size = heap_push(heap, size, h0, 0)

    best_shot = np.inf
    shot_node, has_shot = -1, False
    zero = np.int64(0)
    shot_kinds = (zero, zero, zero, zero, zero)
    shot_lengths = (0.0, 0.0, 0.0, 0.0, 0.0)
    best_h, best_node = np.inf, 0
    expansions = 0
    status = NO_PATH
    end_node = -1
    page = _TILE * _TILE * n_headings
    done = False
    while not done:
        # grow, between passes of the inner loop, whatever one expansion could
        # overflow: the inner loop then reassigns no array, so numba keeps no
        # reference counts inside it
        if n_nodes + n_prims > nodes.shape[0]:
            nodes, links, nclosed = _grow(nodes), _grow(links), _grow(nclosed)
        if size + n_prims + 2 > heap.shape[0]:
            heap = heap_grow(heap)
        if (n_pages + n_prims) * page > pool.shape[0]:
            pool = _grow_pool(pool, n_pages, n_headings)
        done = True  # unless the inner loop stops for room
        while size > 0:
            if (n_nodes + n_prims > nodes.shape[0] or size + n_prims + 2 > heap.shape[0]
                    or (n_pages + n_prims) * page > pool.shape[0]):
                done = False
                break
            f, item, size = heap_pop(heap, size)
            if item == -1:
                if abs(f - best_shot) <= _EPS:
                    status, end_node = OK, shot_node
                    break
                continue
            if nclosed[item] or f > nodes[item, 4] + _EPS:
                continue
            nclosed[item] = True
            expansions += 1
            x, y, yaw, g = nodes[item, 0], nodes[item, 1], nodes[item, 2], nodes[item, 3]
            dist = math.sqrt((x - gx) ** 2 + (y - gy) ** 2)
            if dist <= q.tol_pos and (
                    not has_gyaw or angle_between(yaw, gyaw) <= q.tol_yaw):
                status, end_node, has_shot = OK, item, False
                break
            hh = nodes[item, 4] - g
            if hh < best_h:
                best_h, best_node = hh, item
            if expansions >= s.max_expansions:
                status, end_node = TIMEOUT, best_node
                break
            if expansions % _TIME_CHECK_EVERY == 0:
                with numba.objmode(now="float64"):
                    now = time.perf_counter()
                if now - t_start > s.max_time_s:
                    status, end_node = TIMEOUT, best_node
                    break
            steer_parent = prim_steer[links[item, 1]] if links[item, 1] >= 0 else 0.0
            # the direction the rover drove into this node; none (0) at the root
            dir_parent = prim_dir[links[item, 1]] if links[item, 1] >= 0 else 0.0
            if dist <= s.analytic_max_dist and (expansions - 1) % s.analytic_every == 0:
                if s.allow_reverse:
                    ok, c_shot, kinds, lengths = reverse_shot(
                        x, y, yaw, steer_parent, dir_parent, q, motion, grid, fp, fp_rev,
                        s, best_shot - g)
                else:
                    target_yaw = gyaw if has_gyaw else math.atan2(gy - y, gx - x)
                    ok, c_shot, kinds, lengths = score_shot(
                        x, y, yaw, steer_parent, gx, gy, target_yaw, s.rho, s.max_steer,
                        step, sample_ds, motion.check_every, cost, res, ox, oy, fp,
                        cost_weight, s.steer_weight, steer_change_weight, best_shot - g)
                if ok and g + c_shot < best_shot:
                    best_shot = g + c_shot
                    shot_node, has_shot = item, True
                    shot_kinds, shot_lengths = kinds, lengths
                    size = heap_push(heap, size, best_shot, -1)
            c0, s0 = math.cos(yaw), math.sin(yaw)
            last = n_samples - 1
            # the parent in cell units; no sample of a parent this far inland leaves the map
            u0, v0 = (x - ox) * inv_res, (y - oy) * inv_res
            inland = reach <= u0 < cols - reach and reach <= v0 < rows - reach
            for p in range(n_prims):
                # the child's bin first: a closed bin, or one whose node beats any sweep of
                # this primitive (every sample costs at least ``sample_ds``), skips the sweep
                dx, dy = prim_samples[p, last, 0], prim_samples[p, last, 1]
                px = x + c0 * dx - s0 * dy
                py = y + s0 * dx + c0 * dy
                if px < ox or py < oy or (px - ox) * inv_res >= cols or (py - oy) * inv_res >= rows:
                    continue
                pyaw = yaw + prim_samples[p, last, 2]
                if pyaw < 0.0 or pyaw >= two_pi:
                    pyaw = pyaw % two_pi
                bx, by = int((px - ox) * inv_bin), int((py - oy) * inv_bin)
                heading = int(round(pyaw / dyaw_bin)) % n_headings
                j = _bin_slot(pages, bx, by, heading, tiles_x, n_headings)
                node = pool[j] if j >= 0 else -1
                scale = s.reverse_weight if prim_dir[p] < 0.0 else 1.0
                steer_edge = prim_steer_cost[p] + steer_change_weight * abs(prim_steer[p]
                                                                            - steer_parent)
                if prim_dir[p] * dir_parent < 0.0:  # a gear change (never when forward-only)
                    steer_edge += gear_weight
                if node >= 0 and (nclosed[node] or g + (n_samples * sample_ds * scale
                                                        + steer_edge) >= nodes[node, 3] - _EPS):
                    continue
                # reverse arcs read the ground the rover may back over
                if prim_dir[p] < 0.0:
                    ground, clear, pfp = rev_cost, rev_free_rad, fp_rev
                else:
                    ground, clear, pfp = cost, free_rad, fp
                # the child's own footprint next: most colliding arcs collide at their end,
                # and then the sweep is not needed
                ci, cj = int((py - oy) * inv_res), int((px - ox) * inv_res)
                if (clear[ci // fblock, cj // fblock] <= radius
                        and _collides(px, py, yaw + prim_samples[p, last, 2], res, ox,
                                      oy, pfp)):
                    continue
                acc = 0.0  # sum of the GEP costs under the samples
                valid = True
                for i in range(n_samples):
                    u = u0 + c0 * prim_cells[p, i, 0] - s0 * prim_cells[p, i, 1]
                    v = v0 + s0 * prim_cells[p, i, 0] + c0 * prim_cells[p, i, 1]
                    if not inland and (u < 0.0 or v < 0.0 or u >= cols or v >= rows):
                        valid = False
                        break
                    ci, cj = int(v), int(u)
                    c = ground[ci, cj]
                    if c >= 1.0:
                        valid = False
                        break
                    acc += c
                    # the clearance bound inline: a call passing arrays costs refcounting
                    if (prim_check[i] and i != last
                            and clear[ci // fblock, cj // fblock] <= radius):
                        dx, dy = prim_samples[p, i, 0], prim_samples[p, i, 1]
                        if _collides(x + c0 * dx - s0 * dy, y + s0 * dx + c0 * dy,
                                     yaw + prim_samples[p, i, 2], res, ox, oy, pfp):
                            valid = False
                            break
                if not valid:
                    continue
                gc = g + ((n_samples + cost_weight * acc) * sample_ds * scale + steer_edge)
                if node >= 0 and gc >= nodes[node, 3] - _EPS:
                    continue
                hc = h_weight * _heuristic(px, py, pyaw, q, res, ox, oy, hdist, hblock, hcell,
                                           heur.turn_cost, heur.forward_only)
                if not np.isfinite(hc):
                    continue
                if node < 0:
                    if j < 0:
                        _new_page(pages, pool, n_pages, bx, by, tiles_x, n_headings)
                        n_pages += 1
                        j = _bin_slot(pages, bx, by, heading, tiles_x, n_headings)
                    node = n_nodes
                    n_nodes += 1
                    pool[j] = node
                nodes[node, 0], nodes[node, 1], nodes[node, 2] = px, py, pyaw
                nodes[node, 3], nodes[node, 4] = gc, gc + hc
                links[node, 0], links[node, 1], nclosed[node] = item, p, False
                size = heap_push(heap, size, gc + hc, node)
    if status == NO_PATH and np.isfinite(best_shot):
        status, end_node = OK, shot_node  # open list drained with a shot queued
    if status != OK:
        has_shot = False
    out_kinds, out_lengths = np.zeros(5, dtype=np.int64), np.zeros(5)
    if has_shot:
        for k in range(5):
            out_kinds[k], out_lengths[k] = shot_kinds[k], shot_lengths[k]
    return SearchOutcome(status, end_node, has_shot, out_kinds, out_lengths, expansions,
                         nodes[:n_nodes, 0].copy(), nodes[:n_nodes, 1].copy(),
                         nodes[:n_nodes, 2].copy(), links[:n_nodes, 0].copy(),
                         links[:n_nodes, 1].copy())


@njit(cache=True)
def _chain(parent: np.ndarray, end: int) -> np.ndarray:
    """Node indices from the root to ``end``."""
    n, k = 1, end
    while parent[k] >= 0:
        k = parent[k]
        n += 1
    out = np.empty(n, dtype=np.int64)
    k = end
    for i in range(n - 1, -1, -1):
        out[i] = k
        k = parent[k]
    return out


@functools.lru_cache(maxsize=16)
def _primitives(params: PlannerParams) -> Primitives:
    return build_primitives(params)


def footprint_on(cm: CostMap, params: PlannerParams) -> Footprint:
    """The rover's :class:`Footprint` (``params.rover`` and its margins) on ``cm``."""
    obst = cm.obstacles(params.footprint_cell_m)
    fine, coarse = _tables(params, cm.resolution, obst.block)
    return Footprint(params.footprint_radius_m, *disc_cover(*params.footprint_half_m), obst,
                     fine, coarse)


def start_collides(cm: CostMap, pose: tuple[float, float, float],
                   params: PlannerParams) -> bool:
    """True when the search's footprint check fails at ``pose`` (x, y, yaw) on ``cm``:
    a plan from there would fail at once (the check is conservative by about two cells)."""
    return bool(footprint_collides(float(pose[0]), float(pose[1]), float(pose[2]),
                                   cm.resolution, cm.origin[0], cm.origin[1],
                                   footprint_on(cm, params)))


@functools.lru_cache(maxsize=16)
def _tables(params: PlannerParams, resolution: float, block: int) -> tuple[SpanTable, SpanTable]:
    half_len, half_wid = params.footprint_half_m
    n = params.footprint_yaw_bins
    return (span_table(half_len, half_wid, resolution, n),
            span_table(half_len, half_wid, block * resolution, n))


def _poses(out: SearchOutcome, prims: Primitives, chain: np.ndarray) -> np.ndarray:
    """Output poses (N, 3) of the node ``chain`` (root to ``out.end_node``): the start
    pose, then the checked samples of every primitive (yaw the heading, reverse ones
    included)."""
    nx, ny, nyaw, nprim = out.node_x, out.node_y, out.node_yaw, out.node_prim
    par, kid = chain[:-1], chain[1:]
    local = prims.samples[nprim[kid]][:, prims.check]  # (K, m, 3)
    c, s = np.cos(nyaw[par])[:, None], np.sin(nyaw[par])[:, None]
    x = nx[par][:, None] + c * local[..., 0] - s * local[..., 1]
    y = ny[par][:, None] + s * local[..., 0] + c * local[..., 1]
    yaw = nyaw[par][:, None] + local[..., 2]
    body = np.stack([x, y, yaw], axis=-1).reshape(-1, 3)
    start = np.array([[nx[0], ny[0], nyaw[0]]])
    return np.concatenate([start, body])


def plan_hybrid(cm: CostMap, start: np.ndarray, goal: np.ndarray, has_goal_yaw: bool,
                params: PlannerParams, reverse_map: CostMap | None = None) -> PlanResult:
    """Hybrid A* from pose ``start`` (x, y, yaw) to ``goal`` (x, y, yaw); the goal yaw
    is ignored unless ``has_goal_yaw``. Endpoints must already be validated.
    ``reverse_map``: the ground reverse legs may cross (``cm`` with more cells
    impassable, same grid); None: the same as forward legs."""
    t0 = time.perf_counter()
    res, (ox, oy) = cm.resolution, cm.origin
    fp = footprint_on(cm, params)
    fp_rev, rev_cost = fp, cm.cost
    if reverse_map is not None:
        fp_rev = footprint_on(reverse_map, params)
        rev_cost = reverse_map.cost
    grid = MapGrid(cm.cost, res, ox, oy, rev_cost)
    t1 = time.perf_counter()
    info: dict[str, float] = {"prepare_s": t1 - t0}

    def _fail(message: str, status: str = "no_path") -> PlanResult:
        return PlanResult(status, np.zeros((0, 3)), 0.0, 0.0, 0, time.perf_counter() - t0,
                          "hybrid_astar", message, info)

    if footprint_collides(start[0], start[1], start[2], res, ox, oy, fp):
        return _fail("the footprint at the start pose touches an impassable cell or the "
                     "map edge")
    if has_goal_yaw and footprint_collides(goal[0], goal[1], goal[2], res, ox, oy, fp):
        return _fail("the footprint at the goal pose touches an impassable cell or the "
                     "map edge")
    h, cached = cm.cost_to_go((goal[0], goal[1]), cell_m=params.heuristic_cell_m,
                              cost_weight=params.cost_weight,
                              inscribed_radius_m=params.inscribed_radius_m)
    t2, cpu2 = time.perf_counter(), time.thread_time()
    info.update(heuristic_s=t2 - t1, heuristic_cached=float(cached))
    prims = _primitives(params)
    check_every = max(1, int(params.collision_step_m / prims.sample_ds + 1e-9))
    out = search(
        Query(start[0], start[1], start[2], goal[0], goal[1], goal[2], has_goal_yaw,
              params.goal_tolerance_m, math.radians(params.goal_tolerance_yaw_deg)),
        Motion(prims.samples, prims.check, prims.steer, prims.steer_cost, prims.direction,
               prims.length_m, prims.sample_ds, check_every),
        grid, fp, fp_rev,
        Heuristic(h.dist, h.block, h.cell_m, params.heuristic_weight,
                  params.steer_cost_per_rad, not params.allow_reverse),
        SearchSettings(params.bin_size_m, params.num_headings, params.cost_weight,
                       params.steer_weight, params.steer_change_weight,
                       params.reverse_weight, params.gear_change_weight,
                       params.allow_reverse, params.min_turn_radius_m, params.max_steer_rad,
                       params.analytic_every, params.analytic_max_dist_m,
                       params.max_expansions, max(params.max_time_s - (t2 - t0), 0.0),
                       NODE_CAPACITY, PAGE_CAPACITY))
    status, expansions = out.status, out.expansions
    info["search_s"] = time.perf_counter() - t2
    info["search_cpu_s"] = time.thread_time() - cpu2
    if status == NO_PATH:
        r = _fail("the search exhausted every reachable state" if expansions else
                  "the goal is not connected to the start (grid heuristic)")
        r.expansions = expansions
        return r
    chain = _chain(out.node_parent, out.end_node)
    poses = _poses(out, prims, chain)
    # directions and lengths of the legs driven: the primitives, then the shot's segments
    dirs = prims.direction[out.node_prim[chain[1:]]]
    lengths = np.full(dirs.shape, prims.length_m)
    if out.shot:
        # the shot's poses are exactly the samples its footprint was checked at
        kinds = tuple(int(k) for k in out.shot_kinds)
        seg = tuple(float(v) for v in out.shot_lengths)
        shot = segments_samples(*poses[-1], kinds, seg, params.min_turn_radius_m,
                                prims.sample_ds, check_every)
        poses = np.concatenate([poses, shot[1:]])
        used = out.shot_lengths[out.shot_lengths != 0.0]
        dirs = np.concatenate([dirs, np.sign(used)])
        lengths = np.concatenate([lengths, np.abs(used)])
    poses[:, 2] = np.angle(np.exp(1j * poses[:, 2]))
    info["analytic_shot"] = float(out.shot)
    info["cusps"] = float(np.count_nonzero(dirs[1:] != dirs[:-1]))
    info["reverse_m"] = float(lengths[dirs < 0].sum())
    message = "" if status == OK else "time or expansion limit reached: best partial path"
    return PlanResult(STATUSES[status], poses, path_length(poses),
                      path_cost(poses, cm.cost, res, cm.origin), expansions,
                      time.perf_counter() - t0, "hybrid_astar", message, info)
