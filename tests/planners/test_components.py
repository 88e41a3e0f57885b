"""Pieces of the planners against brute force and analytic cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planner_checks import curvature_from_positions, footprint_cells
from scipy import ndimage

from marstta.planners import SpeedModel, traverse_time
from marstta.planners.distance import edt
from marstta.planners.dubins import (
    WORDS,
    _mod2pi,
    dubins_path,
    dubins_pose,
    dubins_samples,
    dubins_shortest,
    dubins_walker,
    dubins_word,
    walk_pose,
)
from marstta.planners.footprint import (
    Footprint,
    build_obstacle_index,
    disc_cover,
    footprint_collides,
    span_table,
)
from marstta.planners.heap import heap_grow, heap_new, heap_pop, heap_push
from marstta.planners.heuristics import cost_to_go, octile, turn_bound
from marstta.planners.hybrid_astar import score_shot
from marstta.planners.motion import arc_offsets, build_primitives, steering_cost
from marstta.planners.params import PlannerParams
from marstta.planners.radix import radix_grow, radix_new, radix_pop, radix_push

angles = st.floats(-4.0, 4.0)
coords = st.floats(-10.0, 10.0)


@settings(max_examples=200, deadline=None)
@given(x0=coords, y0=coords, a0=angles, x1=coords, y1=coords, a1=angles,
       rho=st.floats(0.5, 5.0))
def test_every_dubins_word_ends_at_the_goal(x0, y0, a0, x1, y1, a1, rho):
    d = math.hypot(x1 - x0, y1 - y0) / rho
    th = _mod2pi(math.atan2(y1 - y0, x1 - x0))
    lengths = []
    for w in range(6):
        ok, t, p, q = dubins_word(w, _mod2pi(a0 - th), _mod2pi(a1 - th), d)
        if not ok:
            continue
        x, y, yaw = dubins_pose(x0, y0, a0, w, t * rho, p * rho, q * rho, rho,
                                (t + p + q) * rho)
        assert math.hypot(x - x1, y - y1) < 1e-6 * max(1.0, rho)
        assert abs(math.remainder(yaw - a1, 2 * math.pi)) < 1e-6
        lengths.append((t + p + q) * rho)
    assert lengths  # LSL or RSR always exists
    w, l0, l1, l2 = dubins_shortest(x0, y0, a0, x1, y1, a1, rho)
    assert l0 + l1 + l2 == pytest.approx(min(lengths))


def test_dubins_path_samples_have_bounded_curvature():
    poses = dubins_path((0.0, 0.0, 0.0), (2.0, 1.0, math.pi), 3.0, 0.05)
    np.testing.assert_allclose(poses[-1], (2.0, 1.0, math.pi), atol=1e-9)
    assert curvature_from_positions(poses[:, :2]).max() <= 1 / 3.0 + 1e-6
    assert len(WORDS) == 6


def test_primitives_respect_the_steering_limit():
    p = PlannerParams()
    prims = build_primitives(p)
    assert p.max_steer_rad == pytest.approx(math.atan(1.5 / 5.0))  # equation 16
    assert np.abs(prims.curvature).max() == pytest.approx(1 / 5.0)
    end = prims.samples[:, -1]
    # full lock turns exactly one heading bin; the middle primitive is straight
    assert np.abs(end[:, 2]).max() == pytest.approx(2 * math.pi / p.num_headings)
    np.testing.assert_allclose(end[p.num_steer // 2], (p.step_m, 0.0, 0.0), atol=1e-12)
    # samples lie on the arc: the curvature measured from positions is the primitive's
    for k, samples in zip(prims.curvature, prims.samples, strict=True):
        xy = np.vstack([[0.0, 0.0], samples[:, :2]])
        np.testing.assert_allclose(curvature_from_positions(xy), abs(k), atol=1e-6)
    cost = steering_cost(np.array([0.0, 0.1, p.max_steer_rad, p.max_steer_rad + 0.01]), p)
    np.testing.assert_allclose(cost[:3], p.steer_weight * np.array([0.0, 0.1, p.max_steer_rad]))
    assert np.isinf(cost[3])  # equation 17


def brute_collides(cost, pose, length, width, res):
    rr, cc = footprint_cells(pose, length, width, res)
    outside = (rr < 0) | (cc < 0) | (rr >= cost.shape[0]) | (cc >= cost.shape[1])
    if outside.any():
        return True
    return bool((cost[rr, cc] >= 1).any())


def footprint_args(cost, res, cell_m=0.1):
    """The :class:`Footprint` of the 1.5 m x 1.0 m rover on ``cost``, coarse cells of
    ``cell_m``."""
    ob = build_obstacle_index(cost, res, cell_m)
    fine, coarse = span_table(0.75, 0.5, res, 360), span_table(0.75, 0.5, ob.block * res, 360)
    return Footprint(math.hypot(0.75, 0.5), *disc_cover(0.75, 0.5), ob, fine, coarse)


def test_footprint_check_sees_the_map_edge_inside_a_partial_coarse_block():
    # 123 x 121 cells with 5-cell coarse blocks: the last block row and column reach
    # 2 and 4 cells past the map, and a footprint poking into them leaves the map
    res = 0.05
    cost = np.zeros((123, 121), dtype=np.float32)
    fp = footprint_args(cost, res, cell_m=0.25)
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(4.0, 6.05, 2000), rng.uniform(4.0, 6.15, 2000),
                             rng.uniform(-4, 4, 2000)])
    outside = [p for p in poses if brute_collides(cost, p, 1.5, 1.0, res)]
    assert len(outside) > 100
    for pose in outside:
        assert footprint_collides(*pose, res, 0.0, 0.0, fp), pose


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_footprint_check_is_conservative_and_tight(seed):
    rng = np.random.default_rng(seed)
    res = 0.05
    cost = np.zeros((120, 120), dtype=np.float32)
    cost[rng.random(cost.shape) < 0.002] = 1.0  # scattered single-cell rocks
    fp = footprint_args(cost, res)
    poses = np.column_stack([rng.uniform(0, 6, 300), rng.uniform(0, 6, 300),
                             rng.uniform(-4, 4, 300)])
    for pose in poses:
        hit = footprint_collides(*pose, res, 0.0, 0.0, fp)
        if brute_collides(cost, pose, 1.5, 1.0, res):
            assert hit, pose  # never misses an impassable cell
        if not brute_collides(cost, pose, 1.5 + 6 * res, 1.0 + 6 * res, res):
            assert not hit, pose  # over-approximates by at most about two cells a side


def test_octile_is_equation_14():
    assert octile(3.0, 4.0) == pytest.approx(4 + (math.sqrt(2) - 1) * 3)
    assert octile(-2.0, 0.0) == 2.0


def test_grid_dijkstra_on_open_ground_and_walls():
    res = 0.05
    cost = np.full((200, 200), 0.2, dtype=np.float32)
    h = cost_to_go(cost, res, (0.0, 0.0), (9.0, 5.0), cell_m=0.1, cost_weight=5.0,
                   inscribed_radius_m=0.5)
    # straight along a row: distance times the per-metre cost 1 + 5 * 0.2
    assert h.dist[50, 10] == pytest.approx(8.0 * 2.0, rel=1e-6)
    assert h.dist[50, 90] == 0.0
    # cells within the inscribed radius of the border are blocked
    assert np.isinf(h.dist[0, 50]) and np.isfinite(h.dist[10, 50])
    cost[:, 100:104] = 1.0  # a wall cuts the map in two
    h = cost_to_go(cost, res, (0.0, 0.0), (9.0, 5.0), cell_m=0.1, cost_weight=5.0,
                   inscribed_radius_m=0.5)
    assert np.isinf(h.dist[50, 10]) and np.isfinite(h.dist[50, 70])


def test_traverse_time_model():
    m = SpeedModel()
    cost = np.zeros((100, 300), dtype=np.float32)
    line = np.column_stack([np.linspace(1, 11, 101), np.full(101, 2.0), np.zeros(101)])
    assert traverse_time(line, cost, 0.05, model=m) == pytest.approx(10 / m.max_speed_m_s)
    cost[:] = 0.5
    slow = traverse_time(line, cost, 0.05, model=m)
    assert slow == pytest.approx(10 / (m.max_speed_m_s * (1 - 0.5 * m.cost_slowdown)))
    # a 90 degree corner: the turn beyond what the turning circle allows is a point turn
    cost[:] = 0.0
    corner = np.array([[1.0, 1.0, 0.0], [3.0, 1.0, 0.0], [3.0, 3.0, math.pi / 2]])
    t = traverse_time(corner, cost, 0.05, model=m)
    turn = math.pi / 2 - 2.0 / m.rover.min_turn_radius_m
    assert t == pytest.approx(4 / m.max_speed_m_s * 1 / (1 - m.steer_slowdown)
                              + turn / m.point_turn_rate_rad_s, rel=1e-6)
    with pytest.raises(ValueError, match="cost_slowdown"):
        SpeedModel(cost_slowdown=1.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_distance_transform_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(1, 60, 2)
    mask = rng.random((rows, cols)) < rng.uniform(0.2, 1.0)
    mask[rng.integers(rows), rng.integers(cols)] = False  # at least one feature
    np.testing.assert_array_equal(edt(mask), ndimage.distance_transform_edt(mask))
    assert np.isinf(edt(np.ones((3, 4), dtype=bool))).all()


@settings(max_examples=100, deadline=None)
@given(x0=coords, y0=coords, a0=angles, x1=coords, y1=coords, a1=angles,
       rho=st.floats(0.5, 5.0))
def test_walking_a_dubins_path_equals_dubins_pose_bit_for_bit(x0, y0, a0, x1, y1, a1, rho):
    w, l0, l1, l2 = dubins_shortest(x0, y0, a0, x1, y1, a1, rho)
    walker = dubins_walker(x0, y0, a0, w, l0, l1, l2, rho)
    total = l0 + l1 + l2
    for s in [total * i / 17 for i in range(18)] + [l0, l0 + l1]:
        assert walk_pose(walker, w, l0, l1, l2, rho, s) == dubins_pose(
            x0, y0, a0, w, l0, l1, l2, rho, s)


def _random_forward_path(rng, kappa_max):
    """End pose and total heading change of a random forward path of arcs with
    curvature within +-kappa_max, from the origin heading 0."""
    x = y = yaw = turned = 0.0
    for _ in range(rng.integers(1, 8)):
        k, s = rng.uniform(-kappa_max, kappa_max), rng.uniform(0.0, 6.0)
        if rng.random() < 0.3:
            k = 0.0
        dx, dy, dyaw = arc_offsets(k, np.array([s]))[0]
        c, sn = math.cos(yaw), math.sin(yaw)
        x, y, yaw = x + c * dx - sn * dy, y + sn * dx + c * dy, yaw + dyaw
        turned += abs(dyaw)
    return x, y, yaw, turned


def test_turn_bound_is_below_the_turning_of_random_forward_paths():
    rng = np.random.default_rng(3)
    for _ in range(3000):
        x, y, yaw, turned = _random_forward_path(rng, 0.4)
        tol, tol_yaw = rng.choice([0.0, 0.25]), rng.choice([0.0, 0.26])
        # the goal anywhere within the tolerances of the path's end
        a, r = rng.uniform(-math.pi, math.pi), tol * math.sqrt(rng.random())
        gx, gy = x + r * math.cos(a), y + r * math.sin(a)
        gyaw = yaw + rng.uniform(-tol_yaw, tol_yaw)
        for has_gyaw in (False, True):
            bound = turn_bound(0.0, 0.0, 0.0, gx, gy, gyaw, has_gyaw, tol + 1e-12,
                               tol_yaw + 1e-12)
            assert bound <= turned + 1e-9, (x, y, yaw, turned, has_gyaw)


def test_turn_bound_of_a_goal_behind_is_half_a_turn():
    assert turn_bound(0.0, 0.0, 0.0, -10.0, 0.0, 0.0, False, 0.25, 0.0) == pytest.approx(
        math.pi - math.asin(0.025))
    # a goal ahead facing back: a U-turn, less the heading tolerance
    assert turn_bound(0.0, 0.0, 0.0, 10.0, 0.0, math.pi, True, 0.25, 0.1) == pytest.approx(
        math.pi - 0.1)
    assert turn_bound(0.0, 0.0, 0.0, 10.0, 0.0, 0.0, True, 0.25, 0.1) == 0.0


def test_min_turn_cost_is_the_cheapest_steering_per_radian():
    p = PlannerParams()
    prims = build_primitives(p)
    turned = np.abs(prims.samples[:, -1, 2])
    per_rad = prims.steer_cost[turned > 0] / turned[turned > 0]
    assert per_rad.min() == pytest.approx(p.min_turn_cost_per_rad)
    assert PlannerParams(allow_reverse=True).min_turn_cost_per_rad == 0.0


def test_two_discs_cover_the_footprint_rectangle():
    offset, radius = disc_cover(0.8, 0.45)
    u, v = np.meshgrid(np.linspace(-0.8, 0.8, 81), np.linspace(-0.45, 0.45, 41))
    inside = np.minimum(np.hypot(u - offset, v), np.hypot(u + offset, v)) <= radius + 1e-12
    assert inside.all()
    assert radius < math.hypot(0.8, 0.45)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_radix_queue_pops_in_key_order(seed):
    # Dijkstra-like use: every push is at least the last key popped
    rng = np.random.default_rng(seed)
    buckets, counts = radix_new(16)
    last, pending, popped = 0, [], []
    for n in range(600):
        if pending and rng.random() < 0.45:
            item, last = radix_pop(buckets, counts, last)
            assert last == min(k for k, _ in pending)
            pending.remove((last, item))
            popped.append((last, item))
        else:
            step = int(rng.choice([0, 1, rng.integers(0, 2**12), rng.integers(0, 2**31)]))
            key = min(last + step, 2**31 - 1)
            if len(pending) + 1 > buckets.shape[1]:
                buckets = radix_grow(buckets, counts)
            radix_push(buckets, counts, last, key, n)
            pending.append((key, n))
    keys = [k for k, _ in popped]
    assert keys == sorted(keys)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_heap_pops_in_key_order_with_its_items(seed):
    rng = np.random.default_rng(seed)
    heap, size, pending = heap_new(16), 0, []
    for n in range(500):
        if pending and rng.random() < 0.4:
            key, item, size = heap_pop(heap, size)
            assert key == min(k for k, _ in pending)
            pending.remove((key, item))  # the item popped is one pushed with that key
        else:
            key = float(rng.choice([rng.random(), 0.5]))  # duplicate keys too
            if size == heap.shape[0]:
                heap = heap_grow(heap)
            size = heap_push(heap, size, key, n - 1)  # items from -1 up
            pending.append((key, n - 1))
    assert size == len(pending)


def test_dubins_shot_score_is_its_cost_over_every_sample():
    """score_shot checks some poses out of order: its verdict and cost must be those of
    checking every sample in order. Ten fixed maps of 60 shots each (random seeds let
    a map with no free shot fail the check that both verdicts were drawn)."""
    verdicts = set()
    for seed in range(10):
        _check_shots(np.random.default_rng(seed), verdicts)
    assert verdicts == {True, False}  # both kinds of shot were drawn


def _check_shots(rng: np.random.Generator, verdicts: set) -> None:
    res, rho, max_steer, step, ds, every = 0.05, 1.5, 0.3, 0.2, 0.05, 3
    cost = (0.5 * rng.random((200, 200))).astype(np.float32)
    cost[rng.random(cost.shape) < 0.0002] = 1.0
    fp = footprint_args(cost, res)
    for _ in range(60):
        x, y, gx, gy = rng.uniform(1.0, 9.0, 4)
        yaw, gyaw = rng.uniform(-math.pi, math.pi, 2)
        ok, c, _, _ = score_shot(x, y, yaw, 0.1, gx, gy, gyaw, rho, max_steer, step, ds,
                                 every, cost, res, 0.0, 0.0, fp, 1.0, 0.5, 0.2, np.inf)
        w, l0, l1, l2 = dubins_shortest(x, y, yaw, gx, gy, gyaw, rho)
        n = max(1, math.ceil((l0 + l1 + l2) / ds))
        poses = dubins_samples(x, y, yaw, w, l0, l1, l2, rho, n)[1:]
        cells = cost[(poses[:, 1] / res).astype(int).clip(0, 199),
                     (poses[:, 0] / res).astype(int).clip(0, 199)]
        inside = (poses[:, :2] >= 0).all(axis=1) & (poses[:, :2] < 10.0).all(axis=1)
        checked = [i for i in range(1, n + 1) if i % every == 0 or i == n]
        expect_ok = bool(inside.all() and (cells < 1.0).all()
                         and not any(footprint_collides(*poses[i - 1], res, 0.0, 0.0, fp)
                                    for i in checked))
        assert ok == expect_ok
        verdicts.add(ok)
        if ok:
            prev, steer = 0.1, 0.0
            for kind, seg in zip(WORDS[w], (l0, l1, l2), strict=True):
                if seg > 0.0:
                    phi = kind * max_steer
                    steer += 0.5 * abs(phi) * seg / step + 0.2 * abs(phi - prev)
                    prev = phi
            terrain = (l0 + l1 + l2) / n * (n + cells.sum(dtype=np.float64))
            assert c == pytest.approx(steer + terrain, rel=1e-12)
