"""Task sampling: distance, clearance, a connected corridor, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.core.grid import COST, GridMap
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
        start, goal = sampler.sample(rng, (4.0, 6.0), edge_margin_m=1.5)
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
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_impossible_tasks_raise():
    sampler = TaskSampler(wall_map(), 1.0, 0.6)
    with pytest.raises(ValueError, match="requested distance"):
        sampler.sample(np.random.default_rng(0), (30.0, 40.0), 1.5)
    blocked = GridMap.from_layers(RES, (0.0, 0.0), **{COST: np.ones((50, 50), np.float32)})
    with pytest.raises(ValueError, match="no passable ground"):
        TaskSampler(blocked, 1.0, 0.6).sample(np.random.default_rng(0), (1.0, 2.0), 0.5)
    with pytest.raises(ValueError, match="clearance_m"):
        TaskSampler(blocked, -1.0, 0.6)
