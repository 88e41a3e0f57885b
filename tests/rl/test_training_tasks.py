"""Training tasks: drawn once on the training terrains, saved, replayed by the curriculum
wrapper on the terrain pool."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from marstta.rl.curriculum import CurriculumStage, CurriculumWrapper
from marstta.rl.tasks import draw_tasks, load_tasks, save_tasks, terrain_seeds

KWARGS = {"terrain_size_m": 20.0, "crossing_distance_m": (6.0, 12.0)}


@pytest.fixture(scope="module")
def tasks():
    return draw_tasks(("easy", "sand_field"), terrains=2, tasks_per_terrain=2, seed=0,
                      env_kwargs=KWARGS)


def test_tasks_are_crossing_tasks_on_the_training_terrains(tasks):
    seeds = terrain_seeds(("easy", "sand_field"), 2)
    assert seeds["easy"] == [2**31, 2**31 + 1]
    assert 0 < len(tasks) <= 8
    for t in tasks:
        assert t.terrain_seed in seeds[t.difficulty]
        assert 6.0 <= t.distance_m <= 12.0
        assert t.sand_m >= 2.0 or t.blocked_m > 0.0  # the crossing family's segment


def test_saved_tasks_round_trip_and_corrupt_files_fail(tasks, tmp_path):
    path = tmp_path / "tasks.json"
    save_tasks(tasks, path, KWARGS)
    loaded, kwargs = load_tasks(path)
    assert loaded == tasks and kwargs["terrain_size_m"] == 20.0
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not a MarsTTA task file"):
        load_tasks(path)
    path.write_text('{"format": 1, "tasks": [{"terrain_seed": 1}]}')
    with pytest.raises(ValueError, match="not a MarsTTA task file"):
        load_tasks(path)


def test_curriculum_wrapper_replays_the_stage_tasks(tasks):
    pool = len({t.terrain_seed for t in tasks})
    env = gym.make("MarsTTA-v0", max_episode_steps=20, terrain_pool=pool, **KWARGS)
    stage = CurriculumStage("sand_field", 6.0, 12.0)
    wrapped = CurriculumWrapper(env, stage, tasks=tuple(tasks))
    expected = wrapped.stage_tasks(stage)
    assert expected and all(t.difficulty == "sand_field" for t in expected)
    seen = set()
    for seed in range(6):
        wrapped.reset(seed=seed if seed == 0 else None)
        base = env.unwrapped
        task = next(t for t in expected if np.allclose(base.goal, t.goal))
        np.testing.assert_allclose(base.rover_pose()[:2], task.start[:2], atol=0.1)
        assert base.terrain.seed == task.terrain_seed
        seen.add(task)
    assert len(seen) > 1 or len(expected) == 1  # the picks vary
    assert len(base._pool) <= pool  # the terrains stay built
    with pytest.raises(ValueError, match="no task"):
        wrapped.set_stage(CurriculumStage("hard", 6.0, 12.0))
    env.close()
