"""Training tasks of the RL baselines: ``crossing`` tasks drawn once on a fixed set of
terrains and replayed.

Drawing a ``crossing`` task costs a terrain generation (about a second for 40 m) and a
reference plan (a few hundred milliseconds). :func:`draw_tasks` pays that once per task,
before training; a training reset then names the terrain by its seed (kept built by the
env's terrain pool) and the task's start and goal, and costs tens of milliseconds
(:class:`marstta.rl.curriculum.CurriculumWrapper`).

The training terrains' seeds start at ``MarsTTAConfig.terrain_pool_seed`` (2**31 by
default, plus ``TERRAIN_SEED_STRIDE`` per difficulty): generated terrains of the
benchmark draw their seeds below 2**31, so held-out evaluation never meets a training
terrain.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from marstta.envs.config import MarsTTAConfig
from marstta.envs.mars_env import MarsTTAEnv

from .checks import positive_int

#: Seeds of the training terrains of one difficulty: terrain_pool_seed + index * stride + k.
TERRAIN_SEED_STRIDE = 1000
#: Version of the task file format.
TASKS_FORMAT = 1


@dataclass(frozen=True)
class TrainingTask:
    """One task: the generated terrain (seed, preset), start (x, y, yaw; m, rad), goal
    (x, y; m), and what the straight segment between them crosses (m of sand and of
    impassable ground)."""

    terrain_seed: int
    difficulty: str
    start: tuple[float, float, float]
    goal: tuple[float, float]
    sand_m: float
    blocked_m: float

    @property
    def distance_m(self) -> float:
        """Start-goal distance (m)."""
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])

    def reset_options(self) -> dict[str, Any]:
        """The ``MarsTTA-v0`` reset options of this task."""
        return {"terrain_seed": self.terrain_seed, "difficulty": self.difficulty,
                "start": np.array(self.start), "goal": np.array(self.goal)}


def terrain_seeds(difficulties: tuple[str, ...], terrains: int,
                  base: int = MarsTTAConfig.terrain_pool_seed) -> dict[str, list[int]]:
    """The training terrain seeds of each difficulty (:data:`TERRAIN_SEED_STRIDE`)."""
    positive_int("terrains", terrains)
    if terrains > TERRAIN_SEED_STRIDE:
        raise ValueError(f"at most {TERRAIN_SEED_STRIDE} terrains per difficulty")
    return {d: [base + i * TERRAIN_SEED_STRIDE + k for k in range(terrains)]
            for i, d in enumerate(difficulties)}


def draw_tasks(difficulties: tuple[str, ...], terrains: int, tasks_per_terrain: int,
               seed: int = 0, env_kwargs: dict[str, Any] | None = None) -> list[TrainingTask]:
    """``crossing`` tasks of ``MarsTTA-v0`` (``env_kwargs`` its settings) on ``terrains``
    training terrains of each of ``difficulties``, ``tasks_per_terrain`` each, drawn with
    env seeds from ``seed``. A terrain that holds no crossing task gives none."""
    positive_int("tasks_per_terrain", tasks_per_terrain)
    kwargs = {**(env_kwargs or {}), "task_family": "crossing"}
    env = MarsTTAEnv(**kwargs)
    rng = np.random.default_rng(seed)
    tasks = []
    try:
        for difficulty, seeds in terrain_seeds(difficulties, terrains).items():
            for terrain_seed in seeds:
                for _ in range(tasks_per_terrain):
                    options = {"terrain_seed": terrain_seed, "difficulty": difficulty}
                    try:
                        env.reset(seed=int(rng.integers(2**31 - 1)), options=options)
                    except ValueError:  # no crossing task on this terrain
                        break
                    t = env.task
                    tasks.append(TrainingTask(terrain_seed, difficulty,
                                              tuple(float(v) for v in t.start),
                                              tuple(float(v) for v in t.goal),
                                              float(t.sand_m), float(t.blocked_m)))
    finally:
        env.close()
    return tasks


def save_tasks(tasks: list[TrainingTask], path: str | Path,
               env_kwargs: dict[str, Any] | None = None) -> None:
    """Write ``tasks`` (and the env settings they were drawn with) as JSON."""
    doc = {"format": TASKS_FORMAT, "env_kwargs": env_kwargs or {},
           "tasks": [asdict(t) for t in tasks]}
    Path(path).write_text(json.dumps(doc, indent=0))


def load_tasks(path: str | Path) -> tuple[list[TrainingTask], dict[str, Any]]:
    """The tasks of a :func:`save_tasks` file and its env settings; ``ValueError`` for a
    file that is not one."""
    try:
        doc = json.loads(Path(path).read_text())
        if doc.get("format") != TASKS_FORMAT:
            raise ValueError(f"format {doc.get('format')!r}, expected {TASKS_FORMAT}")
        tasks = [TrainingTask(int(t["terrain_seed"]), str(t["difficulty"]),
                              tuple(map(float, t["start"])), tuple(map(float, t["goal"])),
                              float(t["sand_m"]), float(t["blocked_m"])) for t in doc["tasks"]]
    except (OSError, KeyError, TypeError, ValueError, json.JSONDecodeError) as err:
        raise ValueError(f"{path} is not a MarsTTA task file: {err}") from err
    if any(len(t.start) != 3 or len(t.goal) != 2 for t in tasks):
        raise ValueError(f"{path}: a task's start must be (x, y, yaw) and its goal (x, y)")
    return tasks, dict(doc.get("env_kwargs", {}))
