"""Classical A*: optimal against a brute-force Dijkstra, straight lines, limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from marstta.planners import PlannerParams, plan

RES = 0.1
W = PlannerParams().cost_weight


def brute_force_cost(cost: np.ndarray, start_rc, goal_rc, res: float, weight: float) -> float:
    """Shortest 8-connected path cost by scipy's Dijkstra on the explicit graph."""
    rows, cols = cost.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for dr, dc in [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = cost[r0:r1, c0:c1]
        b = cost[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        ok = (a < 1) & (b < 1)
        d = res * np.hypot(dr, dc)
        src.append(idx[r0:r1, c0:c1][ok])
        dst.append(idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok])
        w.append((d * (1 + weight * 0.5 * (a + b)))[ok])
    graph = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))),
                       shape=(rows * cols, rows * cols)).tocsr()
    dist = dijkstra(graph, indices=idx[start_rc])
    return float(dist[idx[goal_rc]])


def astar_g(poses: np.ndarray, cost: np.ndarray, res: float, weight: float) -> float:
    """Recompute the search cost of an A* path over its cell centres (poses[1:-1])."""
    cells = np.floor(poses[:, 1::-1] / res).astype(int)  # (row, col)
    a, b = cells[:-1], cells[1:]
    d = res * np.hypot(*(b - a).T)
    ca, cb = cost[a[:, 0], a[:, 1]], cost[b[:, 0], b[:, 1]]
    return float((d * (1 + weight * 0.5 * (ca + cb))).sum())


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_astar_is_optimal_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    cost = rng.random((30, 40)).astype(np.float32)
    cost[rng.random((30, 40)) < 0.25] = 1.0
    free = np.argwhere(cost < 1)
    s, g = free[rng.integers(0, len(free), 2)]
    start = ((s[1] + 0.5) * RES, (s[0] + 0.5) * RES, 0.0)
    goal = ((g[1] + 0.5) * RES, (g[0] + 0.5) * RES)
    ref = brute_force_cost(cost, tuple(s), tuple(g), RES, W)
    r = plan(cost, start, goal, resolution=RES, planner="astar", max_time_s=600.0)
    if not np.isfinite(ref):
        assert r.status == "no_path"
        return
    assert r.ok
    assert astar_g(r.poses, cost, RES, W) == pytest.approx(ref, rel=1e-4)
    # every step is to an 8-neighbour over passable cells
    cells = np.floor(r.poses[:, 1::-1] / RES).astype(int)
    assert (np.abs(np.diff(cells, axis=0)).max(axis=1) <= 1).all()
    assert (cost[cells[:, 0], cells[:, 1]] < 1).all()


def test_scaled_heuristic_stays_optimal_and_follows_in_place_edits():
    # a costly floor makes the heuristic's cheapest per-metre cost large; a cheap road
    # written into the same array afterwards must lower it again (else A* would
    # overestimate and miss the road)
    rng = np.random.default_rng(3)
    cost = (0.6 + 0.4 * rng.random((40, 60))).astype(np.float32) * np.float32(0.999)
    start, goal = (0.55, 0.55, 0.0), (5.85, 3.95)
    s, g = (5, 5), (39, 58)
    r = plan(cost, start, goal, resolution=RES, planner="astar")
    before = brute_force_cost(cost, s, g, RES, W)
    assert astar_g(r.poses, cost, RES, W) == pytest.approx(before, rel=1e-4)
    cost[5, 5:] = 0.0  # a free road east along row 5
    cost[5:, 58] = 0.0  # and north along column 58
    r = plan(cost, start, goal, resolution=RES, planner="astar")
    ref = brute_force_cost(cost, s, g, RES, W)
    assert astar_g(r.poses, cost, RES, W) == pytest.approx(ref, rel=1e-4)
    assert ref < 0.9 * before  # the road pays: a stale heuristic would miss it


def test_straight_line_on_free_ground():
    cost = np.zeros((50, 200), dtype=np.float32)
    r = plan(cost, (0.55, 2.55, 0.3), (18.55, 2.55), resolution=RES, planner="astar")
    assert r.ok
    np.testing.assert_allclose(r.poses[:, 1], 2.55)
    assert r.length_m == pytest.approx(18.0)
    assert r.poses[0, 2] == 0.3 and np.allclose(r.poses[1:, 2], 0.0)


def test_astar_no_path_and_limits():
    cost = np.zeros((60, 60), dtype=np.float32)
    cost[:, 30] = 1.0  # a wall from edge to edge
    r = plan(cost, (1.0, 1.0, 0.0), (5.0, 5.0), resolution=RES, planner="astar")
    assert r.status == "no_path" and r.poses.shape == (0, 3)
    cost[0, 30] = 0.0  # one gap
    r = plan(cost, (1.0, 1.0, 0.0), (5.0, 5.0), resolution=RES, planner="astar",
             max_expansions=10)
    assert r.status == "timeout" and r.expansions == 10
    np.testing.assert_allclose(r.poses[0], (1.0, 1.0, 0.0))
    r = plan(cost, (1.0, 1.0, 0.0), (5.0, 5.0, 1.0), resolution=RES, planner="astar")
    assert r.ok and r.poses[-1, 2] == 1.0
    assert (r.poses[:, 1].min() < 0.1)  # through the gap at row 0


def test_queue_grown_mid_search_gives_the_same_path(monkeypatch):
    # radix buckets of 16 entries at first: the queue regrows between passes of the
    # inner loop and the search must find exactly what it finds without regrowing
    from marstta.planners import astar

    rng = np.random.default_rng(3)
    cost = rng.random((120, 160)).astype(np.float32) * 0.8
    cost[rng.random(cost.shape) < 0.15] = 1.0
    cost[5, 5] = cost[110, 150] = 0.0
    start, goal = (5.5 * RES, 5.5 * RES, 0.0), (150.5 * RES, 110.5 * RES)
    big = plan(cost, start, goal, resolution=RES, planner="astar")
    monkeypatch.setattr(astar, "QUEUE_CAPACITY", 16)
    r = plan(cost, start, goal, resolution=RES, planner="astar")
    assert r.status == big.status and r.expansions == big.expansions > 1000
    np.testing.assert_array_equal(r.poses, big.poses)
