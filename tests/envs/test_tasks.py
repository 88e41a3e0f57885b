"""Task sampling: distance, clearance, a connected corridor, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.core.classes import TerrainClass
from marstta.core.grid import COST, LABEL, GridMap
from marstta.envs.tasks import TaskSampler

RES = 0.1


def wall_map() -> GridMap:
    """20 m square, free but for a wall across x = 10 m with no gap."""
    cost = np.zeros((200, 200), np.float32)
    cost[:, 98:102] = 1.0
    return GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost})


def test_tasks_keep_their_distance_clearance_and_side_of_the_wall():
    sampler = TaskSampler(wall_map(), clearance_m=1.0, corridor_clearance_m=0.6)
    rng = np.random.default_rng(0)
    for _ in range(50):
        task = sampler.sample(rng, (4.0, 6.0), edge_margin_m=1.5)
        start, goal = task.start, task.goal
        assert 4.0 <= np.hypot(*(goal - start[:2])) <= 6.0
        for xy in (start[:2], goal):
            assert 1.5 <= xy[0] <= 18.5 and 1.5 <= xy[1] <= 18.5
            assert abs(xy[0] - 10.0) >= 1.2  # wall half width 0.2 + clearance 1.0
        assert (start[0] < 10.0) == (goal[0] < 10.0)  # the wall has no gap
        bearing = np.arctan2(*(goal - start[:2])[::-1])
        assert abs(np.angle(np.exp(1j * (start[2] - bearing)))) <= np.pi / 4 + 1e-9


def test_the_same_seed_draws_the_same_task():
    sampler = TaskSampler(wall_map(), 1.0, 0.6)
    a = sampler.sample(np.random.default_rng(7), (4.0, 6.0), 1.5)
    b = sampler.sample(np.random.default_rng(7), (4.0, 6.0), 1.5)
    np.testing.assert_array_equal(a.start, b.start)
    np.testing.assert_array_equal(a.goal, b.goal)


def test_impossible_tasks_raise():
    sampler = TaskSampler(wall_map(), 1.0, 0.6)
    with pytest.raises(ValueError, match="requested distance"):
        sampler.sample(np.random.default_rng(0), (30.0, 40.0), 1.5)
    blocked = GridMap.from_layers(RES, (0.0, 0.0), **{COST: np.ones((50, 50), np.float32)})
    with pytest.raises(ValueError, match="no passable ground"):
        TaskSampler(blocked, 1.0, 0.6).sample(np.random.default_rng(0), (1.0, 2.0), 0.5)
    with pytest.raises(ValueError, match="clearance_m"):
        TaskSampler(blocked, -1.0, 0.6)


def sand_band_map() -> GridMap:
    """40 m square of soil with a sand band (impassable to GEP) at 18-22 m x, 5-35 m y."""
    cost = np.zeros((400, 400), np.float32)
    labels = np.full((400, 400), TerrainClass.SOIL, np.uint8)
    labels[50:350, 180:220] = TerrainClass.SAND
    cost[50:350, 180:220] = 1.0
    return GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost, LABEL: labels})


def sand_along(labels: np.ndarray, res: float, start: np.ndarray, goal: np.ndarray) -> float:
    """Metres of sand on the segment, counted on 1 cm steps (independent of the sampler)."""
    n = int(np.hypot(*(goal - start)) / 0.01) + 1
    pts = start + np.linspace(0.0, 1.0, n)[:, None] * (goal - start)
    rc = np.floor(pts[:, ::-1] / res).astype(int)
    return float((labels[rc[:, 0], rc[:, 1]] == TerrainClass.SAND).sum() * 0.01)


def test_crossing_tasks_cross_the_sand_and_pass_the_feasibility_check():
    grid = sand_band_map()
    sampler = TaskSampler(grid, clearance_m=1.0, corridor_clearance_m=0.6)
    seen = []
    verdicts = {}

    def feasible(start, goal):
        seen.append((start.copy(), goal.copy()))
        # every other candidate is refused, from all its poses
        return verdicts.setdefault(tuple(goal), len(verdicts) % 2 == 1)

    rng = np.random.default_rng(1)
    for _ in range(10):
        task = sampler.sample(rng, (15.0, 30.0), 2.0, "crossing", 2.0, feasible=feasible)
        assert task.family == "crossing"
        assert 15.0 <= np.hypot(*(task.goal - task.start[:2])) <= 30.0
        sand = sand_along(grid[LABEL], RES, task.start[:2], task.goal)
        assert sand >= 2.0 and abs(sand - task.sand_m) < 0.1
        np.testing.assert_array_equal(seen[-1][1], task.goal)  # the last check admitted it
        np.testing.assert_array_equal(seen[-9][0], task.start)  # from its pose and 8 more
    assert len(verdicts) == 20 and len(seen) == 10 * (1 + 9)


def test_crossing_falls_back_to_impassable_ground_and_gives_up_clearly():
    cost = np.zeros((400, 400), np.float32)
    cost[150:250, 195:205] = 1.0  # a rock field, no sand anywhere
    grid = GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost})
    sampler = TaskSampler(grid, 1.0, 0.6)
    task = sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "crossing")
    assert task.sand_m == 0.0 and task.blocked_m > 0.0
    with pytest.raises(ValueError, match="feasibility"):
        sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "crossing",
                       feasible=lambda s, g: False)
    with pytest.raises(ValueError, match="family"):
        sampler.sample(np.random.default_rng(0), (15.0, 30.0), 2.0, "scenic")


def test_the_env_draws_crossing_tasks_over_the_terrain_sand():
    from marstta.envs.mars_env import MarsTTAEnv

    env = MarsTTAEnv(difficulty="sand_field", task_family="crossing")
    try:
        sand = []
        for seed in range(4):
            obs, _ = env.reset(seed=seed)
            task, t = env.task, env.terrain
            assert task.family == "crossing"
            assert 15.0 <= float(obs["goal"][2]) <= 30.5  # the rover settled near the start
            # independent of the sampler: the true labels at the terrain's own resolution
            o = np.asarray(t.origin)
            sand.append(sand_along(t.labels, t.resolution, task.start[:2] - o, task.goal - o))
        assert sum(s >= 2.0 for s in sand) >= 3, sand
    finally:
        env.close()
    with pytest.raises(ValueError, match="task_family"):
        MarsTTAEnv(task_family="scenic")


def test_a_terrain_without_a_task_is_redrawn_a_few_times_then_the_reset_fails():
    from marstta.envs.mars_env import MAX_TERRAIN_DRAWS, MarsTTAEnv

    env = MarsTTAEnv(terrain_size_m=12.0, task_family="crossing",
                     crossing_distance_m=(20.0, 25.0))  # longer than the map allows
    generated = []
    make = env._generate_terrain
    env._generate_terrain = lambda options: generated.append(1) or make(options)
    try:
        with pytest.raises(ValueError, match="crossing"):
            env.reset(seed=0)
        assert len(generated) == MAX_TERRAIN_DRAWS
        generated.clear()
        with pytest.raises(ValueError, match="crossing"):  # a given terrain is kept
            env.reset(seed=0, options={"terrain": env.terrain})
        assert not generated
    finally:
        env.close()


def test_perturbed_starts_are_the_start_and_the_corners_around_it():
    from marstta.envs.tasks import START_JITTER_DEG, START_JITTER_M, perturbed_starts

    pose = np.array([3.0, 4.0, 0.7])
    poses = perturbed_starts(pose)
    np.testing.assert_array_equal(poses[0], pose)
    assert poses.shape == (9, 3) and len({tuple(p) for p in poses}) == 9
    c, s = np.cos(0.7), np.sin(0.7)
    along = (poses[1:, :2] - pose[:2]) @ np.array([c, s])
    across = (poses[1:, :2] - pose[:2]) @ np.array([-s, c])
    np.testing.assert_allclose(np.abs(along), START_JITTER_M)
    np.testing.assert_allclose(np.abs(across), START_JITTER_M)
    np.testing.assert_allclose(np.abs(poses[1:, 2] - 0.7), np.radians(START_JITTER_DEG))


def test_a_start_feasible_only_at_its_exact_pose_is_rejected():
    grid = sand_band_map()
    calls = []

    def exact_only(pose, goal):  # feasible from the cell centre drawn, nowhere near it
        calls.append(pose)
        return bool(np.allclose((pose[:2] / RES) % 1.0, 0.5))

    sampler = TaskSampler(grid, 1.0, 0.6)
    for family in ("crossing", "any"):
        if family == "any":  # the any family is not checked at all
            sampler.sample(np.random.default_rng(2), (15.0, 30.0), 2.0, family,
                           feasible=exact_only)
            continue
        with pytest.raises(ValueError, match="feasibility"):
            sampler.sample(np.random.default_rng(2), (15.0, 30.0), 2.0, family,
                           feasible=exact_only)
    assert len(calls) == 2 * 16  # each candidate: its exact pose passes, the next refuses


def bend_map(margin_m: float) -> tuple[GridMap, np.ndarray, np.ndarray]:
    """A 30 m square impassable but for a corridor: the footprint's sweep (plus
    ``margin_m`` on every side) along 2 m straight, a 90 deg left turn of radius exactly
    R_mr = 5 m and 3 m straight; and the start pose and goal at its ends."""
    from scipy.ndimage import binary_dilation

    from marstta.core.rover import RoverSpec

    rover = RoverSpec()
    r = rover.min_turn_radius_m
    s = np.linspace(0.0, 2.0 + np.pi / 2 * r + 3.0, 2000)
    x0, y0 = 8.0, 8.0
    arc = np.clip(s - 2.0, 0.0, np.pi / 2 * r) / r  # heading turned
    x = x0 + np.minimum(s, 2.0) + r * np.sin(arc)
    y = y0 + r * (1.0 - np.cos(arc)) + np.maximum(s - 2.0 - np.pi / 2 * r, 0.0)
    yaw = arc
    n = 300
    cy, cx = (np.mgrid[0:n, 0:n] + 0.5) * RES
    free = np.zeros((n, n), bool)
    half_l, half_w = rover.length_m / 2 + margin_m, rover.width_m / 2 + margin_m
    for px, py, a in zip(x[::10], y[::10], yaw[::10], strict=True):
        u = (cx - px) * np.cos(a) + (cy - py) * np.sin(a)
        v = -(cx - px) * np.sin(a) + (cy - py) * np.cos(a)
        free |= (np.abs(u) <= half_l) & (np.abs(v) <= half_w)
    free = binary_dilation(free, iterations=1)
    cost = np.where(free, 0.0, 1.0).astype(np.float32)
    return (GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost}),
            np.array([x[0] + 0.5, y[0], 0.0]), np.array([x[-1], y[-1] - 0.5]))


def test_a_start_that_needs_full_lock_is_refused_at_the_navigators_planning_radius():
    """The knife edge of issue 28: a bend the rover rounds only at R_mr (5 m): the old
    check (hybrid A* at R_mr from the exact pose) admitted it; the navigator plans at
    6.25 m (its steering reserve), and so does the sampler's check now."""
    from marstta.core.rover import RoverSpec
    from marstta.envs.tasks import ReferencePlan
    from marstta.planners.margins import PlanningMargins

    grid, start, goal = bend_map(margin_m=0.15)  # 0.2 m: room for the wider arcs too
    rover = RoverSpec()
    at_r_mr = ReferencePlan(grid, rover, 0.5, 0.5, PlanningMargins(steer_reserve=0.0))
    assert at_r_mr(start, goal)
    assert not ReferencePlan(grid, rover, 0.5, 0.5)(start, goal)


def drift_map(rock_x: float | None = None, grade_deg: float = 0.0
              ) -> tuple[TaskSampler, GridMap]:
    """40 m of soil with a band of drift sand at x 18-21 m, y 10-34 m, loose sand below it
    (and a rock column at ``rock_x``), its ground rising ``grade_deg`` along +x; the
    sampler with its ground map."""
    from marstta.core.grid import ELEVATION, GROUND
    from marstta.envs.soils import SAND_GROUND_ID

    cost = np.zeros((400, 400), np.float32)
    labels = np.full((400, 400), TerrainClass.SOIL, np.uint8)
    ground = np.zeros((400, 400), np.uint8)
    labels[:340, 180:210] = TerrainClass.SAND
    cost[:340, 180:210] = 1.0
    ground[:340, 180:210] = SAND_GROUND_ID["drift"]
    ground[:100, 180:210] = SAND_GROUND_ID["loose"]  # loose sand below y = 10 m
    if rock_x is not None:
        cost[:, int(rock_x / RES)] = 1.0
        labels[:, int(rock_x / RES)] = TerrainClass.ROCK
    z = np.tan(np.radians(grade_deg)) * (np.arange(400) + 0.5) * RES * np.ones((400, 1))
    grid = GridMap.from_layers(RES, (0.0, 0.0), **{COST: cost, LABEL: labels, ELEVATION: z})
    grounds = GridMap.from_layers(RES, (0.0, 0.0), **{LABEL: labels, GROUND: ground})
    return TaskSampler(grid, 1.0, 0.6, grounds=grounds), grid


def test_trap_run_measures_entrapping_sand_before_other_obstacles_on_every_track():
    sampler, _ = drift_map()
    start = np.array([10.0, 20.0])
    goals = np.array([[30.0, 20.0], [30.0, 5.0]])
    run = sampler.trap_run(start, goals, track_m=1.0)
    assert abs(run[0] - 3.0) < 0.1  # straight across the 3 m band
    assert abs(run[1] - 3.0) < 0.1  # obliquely: 3.75 m per track, 3 m under them all
    assert sampler.trap_run(np.array([10.0, 5.0]), goals[1:], 1.0)[0] == 0.0  # loose sand
    # the centre line and the left track cross drift sand, the right track loose sand
    assert sampler.trap_run(np.array([10.0, 10.3]), np.array([[30.0, 10.3]]), 1.0)[0] == 0.0
    assert sampler.trap_run(np.array([10.0, 10.6]), np.array([[30.0, 10.6]]), 1.0)[0] > 2.9
    rocky, _ = drift_map(rock_x=15.0)
    assert rocky.trap_run(start, goals[:1], 1.0)[0] == 0.0  # a rock comes first
    # down 2 deg it still entraps, down 5 deg gravity pulls the rover through
    runs = {grade: drift_map(grade_deg=grade)[0].trap_run(start, goals[:1], 1.0)[0]
            for grade in (-2.0, -5.0, 5.0)}
    assert abs(runs[-2.0] - 3.0) < 0.1 and abs(runs[5.0] - 3.0) < 0.1
    assert runs[-5.0] < 0.5  # a cell's width: the elevation is the 0.1 m cell's
    assert TaskSampler(sand_band_map(), 1.0, 0.6).trap_run(start, goals, 1.0).max() == 0.0


def test_hazard_tasks_face_the_goal_across_drift_sand():
    sampler, _ = drift_map()
    rng = np.random.default_rng(3)
    for _ in range(5):
        task = sampler.sample(rng, (15.0, 30.0), 2.0, "hazard", feasible=None)
        bearing = np.arctan2(*(task.goal - task.start[:2])[::-1])
        assert task.family == "hazard" and abs(task.start[2] - bearing) < 1e-12
        assert task.trap_m >= 3.0
        assert np.hypot(*(task.goal - task.start[:2])) >= 15.0
    with pytest.raises(ValueError, match="ground map"):
        TaskSampler(sand_band_map(), 1.0, 0.6).sample(rng, (15.0, 30.0), 2.0, "hazard")
    with pytest.raises(ValueError, match="min_trap_m"):
        sampler.sample(rng, (15.0, 30.0), 2.0, "hazard", min_trap_m=0.0)
