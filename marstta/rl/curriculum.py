"""Easy-to-hard curriculum over terrain difficulty and start-goal distance.

:class:`Curriculum` is the schedule (which stage, when to move on);
:class:`CurriculumWrapper` applies a stage to one ``MarsTTA-v0`` env at its resets;
:class:`marstta.rl.train.CurriculumCallback` feeds the schedule with finished episodes and
tells the (sub-process) envs to move on.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from typing import Any

import gymnasium as gym
import numpy as np

from marstta.core.validation import positive, unit_interval
from marstta.envs.terrain.generation import DIFFICULTIES

from .checks import positive_int
from .tasks import TrainingTask


@dataclass(frozen=True)
class CurriculumStage:
    """One stage: terrain preset and start-goal distance range (m)."""

    difficulty: str
    goal_distance_min_m: float
    goal_distance_max_m: float

    def __post_init__(self) -> None:
        if self.difficulty not in DIFFICULTIES:
            raise ValueError(f"difficulty must be one of {sorted(DIFFICULTIES)}, "
                             f"got {self.difficulty!r}")
        positive("goal_distance_min_m", self.goal_distance_min_m)
        if self.goal_distance_max_m < self.goal_distance_min_m:
            raise ValueError("goal_distance_max_m must be >= goal_distance_min_m")


#: The default schedule: the env's default task length on easy ground, then on medium.
#: Shorter hops are not easier: with the 5 m minimum turning radius a goal at distance d
#: and bearing b is out of reach of forward arcs when d < 2 R_mr sin(b) (7 m at 45 deg).
DEFAULT_STAGES = (
    CurriculumStage("easy", 8.0, 12.0),
    CurriculumStage("easy", 8.0, 15.0),
    CurriculumStage("medium", 8.0, 15.0),
)


def parse_stages(text: str) -> tuple[CurriculumStage, ...]:
    """``"easy:8:12,medium:8:15"`` -> stages (difficulty:min_m:max_m, comma-separated)."""
    stages = []
    for item in text.split(","):
        parts = item.strip().split(":")
        if len(parts) != 3:
            raise ValueError(f"a stage is DIFFICULTY:MIN_M:MAX_M, got {item!r}")
        try:
            low, high = float(parts[1]), float(parts[2])
        except ValueError as err:
            raise ValueError(f"stage distances must be numbers, got {item!r}") from err
        stages.append(CurriculumStage(parts[0], low, high))
    return tuple(stages)


@dataclass(frozen=True)
class CurriculumParams:
    """When to move on: ``success_to_advance`` success rate over the last ``window``
    episodes of the current stage (at least ``window`` of them)."""

    stages: tuple[CurriculumStage, ...] = DEFAULT_STAGES
    success_to_advance: float = 0.5
    window: int = 100

    def __post_init__(self) -> None:
        if not self.stages or not all(isinstance(s, CurriculumStage) for s in self.stages):
            raise ValueError("stages must be a non-empty tuple of CurriculumStage")
        unit_interval("success_to_advance", self.success_to_advance)
        positive_int("window", self.window)


class Curriculum:
    """The stage schedule: :meth:`record` episode outcomes, read :attr:`stage_index`."""

    def __init__(self, params: CurriculumParams = CurriculumParams(), stage_index: int = 0):
        if not 0 <= stage_index < len(params.stages):
            raise ValueError(f"stage_index must be in [0, {len(params.stages)}), got {stage_index}")
        self.params = params
        self.stage_index = int(stage_index)
        self._recent: deque[bool] = deque(maxlen=params.window)

    @property
    def stage(self) -> CurriculumStage:
        return self.params.stages[self.stage_index]

    @property
    def success_rate(self) -> float:
        """Success rate over the recent episodes of this stage (0 with none)."""
        return sum(self._recent) / len(self._recent) if self._recent else 0.0

    def record(self, success: bool) -> bool:
        """Count one finished episode; True when this moved to the next stage."""
        self._recent.append(bool(success))
        p = self.params
        if (self.stage_index + 1 < len(p.stages) and len(self._recent) == p.window
                and self.success_rate >= p.success_to_advance):
            self.stage_index += 1
            self._recent.clear()
            return True
        return False


class CurriculumWrapper(gym.Wrapper):
    """Applies a :class:`CurriculumStage` to a ``MarsTTA-v0`` env at each reset.

    Without ``tasks`` the env draws its tasks (of the env's task family) with the stage's
    preset and distances, on a new terrain only every ``episodes_per_terrain`` episodes
    (terrain generation dominates the reset time; start and goal are new every episode).
    With ``tasks`` (:class:`marstta.rl.tasks.TrainingTask`, drawn beforehand) each reset
    replays one of those of the stage's preset whose start-goal distance lies in the
    stage's range, picked uniformly (the seed of a reset seeds the pick).
    """

    def __init__(self, env: gym.Env, stage: CurriculumStage, episodes_per_terrain: int = 1,
                 tasks: tuple[TrainingTask, ...] = ()):
        super().__init__(env)
        self.episodes_per_terrain = positive_int("episodes_per_terrain", episodes_per_terrain)
        self.tasks = tuple(tasks)
        self._rng = np.random.default_rng()
        self._episodes = 0
        self._stage = stage
        self._stage_changed = True
        self._apply(stage)

    def stage_tasks(self, stage: CurriculumStage) -> tuple[TrainingTask, ...]:
        """The tasks of ``stage``: its preset, start-goal distance in its range."""
        return tuple(t for t in self.tasks if t.difficulty == stage.difficulty
                     and stage.goal_distance_min_m <= t.distance_m <= stage.goal_distance_max_m)

    def set_stage(self, stage: CurriculumStage) -> None:
        """Use ``stage`` from the next reset on (a new terrain is drawn then)."""
        if not isinstance(stage, CurriculumStage):
            raise ValueError(f"stage must be a CurriculumStage, got {type(stage).__name__}")
        self._stage_changed = self._stage_changed or stage != self._stage
        self._stage = stage
        self._apply(stage)

    def _apply(self, stage: CurriculumStage) -> None:
        if self.tasks:
            self._stage_pool = self.stage_tasks(stage)
            if not self._stage_pool:
                raise ValueError(f"no task of {len(self.tasks)} fits the stage {stage}")
            return
        base = self.env.unwrapped
        base.config = replace(base.config, difficulty=stage.difficulty,
                              goal_distance_min_m=stage.goal_distance_min_m,
                              goal_distance_max_m=stage.goal_distance_max_m,
                              new_terrain_each_reset=False)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = {} if options is None else dict(options)
        if self.tasks:
            if seed is not None:
                self._rng = np.random.default_rng(seed)
            task = self._stage_pool[int(self._rng.integers(len(self._stage_pool)))]
            self._episodes += 1
            return self.env.reset(seed=seed, options={**task.reset_options(), **options})
        if self._stage_changed or self._episodes % self.episodes_per_terrain == 0:
            options.setdefault("difficulty", self._stage.difficulty)  # forces a new terrain
            self._stage_changed = False
        self._episodes += 1
        return self.env.reset(seed=seed, options=options)


class SeedCycleWrapper(gym.Wrapper):
    """Resets with ``seeds`` in turn, ignoring the seed asked for: the same held-out
    episodes at every evaluation when ``n_eval_episodes == len(seeds)``."""

    def __init__(self, env: gym.Env, seeds: tuple[int, ...]):
        super().__init__(env)
        if not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
            raise ValueError(f"seeds must be a non-empty sequence of non-negative ints, "
                             f"got {seeds!r}")
        self.seeds = tuple(seeds)
        self._next = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        s = self.seeds[self._next % len(self.seeds)]
        self._next += 1
        return self.env.reset(seed=s, options=options)
