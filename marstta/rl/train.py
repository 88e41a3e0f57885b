"""Train PPO (or SAC) on ``MarsTTA-v0`` with stable-baselines3.

``train(TrainConfig(...), out_dir)``: ``SubprocVecEnv`` (or ``DummyVecEnv``) of
``Monitor(GoalShapingWrapper(CurriculumWrapper(MarsTTA-v0)))`` envs (with
``geodesic_reward``, ``GeodesicRewardWrapper`` inside the shaping) under ``VecNormalize``
(state and goal only), an ``EvalCallback`` on held-out seeds, time-based checkpoints that a
stop at any moment leaves usable, CSV logs (and TensorBoard when ``tensorboard`` is
installed), and the easy-to-hard curriculum of :mod:`marstta.rl.curriculum`. The training
reward is shaped (:mod:`marstta.rl.shaping`, and :mod:`marstta.rl.geodesic` when asked);
the held-out evaluation scores the env's own reward.

Folder ``out_dir`` after (or during) a run::

    config.json                 the TrainConfig
    checkpoints/model.zip       the SB3 model, to resume (``resume=True``)
    checkpoints/vecnormalize.pkl
    checkpoints/state.json      timesteps, wall time, curriculum stage
    checkpoints/policy.pt       the latest policy, exported (:mod:`marstta.rl.policy_io`)
    best/policy.pt              the policy with the best mean eval reward so far
    warm_start/policy.pt        the behaviour clone before PPO (when warm-started)
    tasks.json                  the crossing training tasks (``crossing_terrains`` > 0)
    eval/evaluations.npz        EvalCallback's log (rewards, lengths, successes)
    logs/run_<T>/progress.csv   training curves, one folder per (re)start at timestep T
    logs/monitor_<i>.monitor.csv  per-episode returns, collisions, roll-overs, entrapments
"""

from __future__ import annotations

import functools
import importlib.util
import json
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

import marstta  # noqa: F401  (registers MarsTTA-v0 in the worker processes too)
from marstta.core.validation import non_negative, positive
from marstta.envs.config import MarsTTAConfig
from marstta.nav.agents import available_agents

from .checks import non_negative_int, positive_int
from .curriculum import (
    Curriculum,
    CurriculumParams,
    CurriculumStage,
    CurriculumWrapper,
    SeedCycleWrapper,
)
from .geodesic import GeodesicRewardWrapper
from .imitation import collect_demonstrations, warm_start
from .policy import MarsTTAExtractor
from .policy_io import export_policy
from .shaping import GoalShapingWrapper, ShapingParams
from .tasks import TrainingTask, draw_tasks, load_tasks, save_tasks

#: Episode statistics Monitor records (besides return and length).
INFO_KEYWORDS = ("collisions", "rolled_over", "entrapped", "is_success")
#: Only these observation keys are normalised (the map patch is in metres and [0, 1], the
#: goal is read as its bearing and distance: :func:`marstta.rl.policy.goal_features`).
NORM_OBS_KEYS = ("state",)
ALGOS = {"ppo": PPO, "sac": SAC}


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run depends on (the seed included); saved as config.json."""

    algo: str = "ppo"
    total_timesteps: int = 1_000_000
    seed: int = 0
    n_envs: int = 2
    subprocess: bool = True
    torch_threads: int = 1
    #: env: terrain side (m, small terrains reset faster), episode cap, MarsTTAConfig overrides
    terrain_size_m: float = 24.0
    max_episode_steps: int = 400
    episodes_per_terrain: int = 4
    #: ``crossing`` training tasks (:mod:`marstta.rl.tasks`): this many terrains of each
    #: curriculum preset, ``tasks_per_terrain`` tasks each, drawn once into
    #: ``out_dir/tasks.json`` (0: the env draws ``any`` tasks at every reset instead)
    crossing_terrains: int = 0
    tasks_per_terrain: int = 16
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    curriculum: CurriculumParams = field(default_factory=CurriculumParams)
    #: training-only reward shaping (:mod:`marstta.rl.shaping`)
    shaping: ShapingParams = field(default_factory=ShapingParams)
    #: training-only, privileged: progress paid along the geodesic of the ground truth
    #: instead of the straight line (:class:`marstta.rl.geodesic.GeodesicRewardWrapper`)
    geodesic_reward: bool = False
    #: held-out evaluation: seeds (one episode each), task, frequency (total env steps)
    eval_seeds: tuple[int, ...] = tuple(range(800, 810))
    eval_stage: CurriculumStage = CurriculumStage("easy", 8.0, 15.0)
    eval_max_episode_steps: int = 750
    eval_every_steps: int = 20_000
    checkpoint_every_s: float = 300.0
    #: stop (with a final checkpoint) once the run's wall time, resumes included, passes this
    max_wall_time_s: float | None = None
    #: PPO only: behaviour-clone the agent ``warm_start_teacher`` first
    #: (:mod:`marstta.rl.imitation`) on this many env steps (all envs together; 0: start
    #: from random weights), for epochs, with this Gaussian noise on the teacher's
    #: executed actions
    warm_start_teacher: str = "straight"
    warm_start_steps: int = 10_000
    warm_start_epochs: int = 10
    warm_start_noise: float = 0.3
    #: optimiser (PPO uses n_steps, n_epochs, gae_lambda, clip_range; SAC buffer_size,
    #: learning_starts)
    learning_rate: float = 1e-4
    gamma: float = 0.995
    batch_size: int = 256
    n_steps: int = 1024
    n_epochs: int = 5
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    #: initial log standard deviation of PPO's Gaussian actions (0: std 1 on [-1, 1])
    log_std_init: float = -1.0
    buffer_size: int = 20_000
    learning_starts: int = 1_000
    pi_layers: tuple[int, ...] = (64, 64)
    vf_layers: tuple[int, ...] = (64, 64)

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {self.algo!r}")
        for name in ("total_timesteps", "n_envs", "torch_threads", "max_episode_steps",
                     "episodes_per_terrain", "eval_max_episode_steps", "eval_every_steps",
                     "tasks_per_terrain",
                     "batch_size", "n_steps", "n_epochs", "buffer_size", "warm_start_epochs"):
            positive_int(name, getattr(self, name))
        for name in ("terrain_size_m", "checkpoint_every_s", "learning_rate", "gamma",
                     "clip_range"):
            positive(name, getattr(self, name))
        non_negative("warm_start_noise", self.warm_start_noise)
        if not isinstance(self.geodesic_reward, bool):
            raise ValueError(f"geodesic_reward must be true or false, got {self.geodesic_reward!r}")
        if not 0.0 <= self.gae_lambda <= 1.0 or not 0.0 < self.gamma <= 1.0:
            raise ValueError("gamma must be in (0, 1] and gae_lambda in [0, 1]")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {self.seed!r}")
        if not self.eval_seeds or not all(isinstance(s, int) for s in self.eval_seeds):
            raise ValueError("eval_seeds must be a non-empty tuple of ints")
        if not all(isinstance(w, int) and w > 0 for w in (*self.pi_layers, *self.vf_layers)):
            raise ValueError("pi_layers and vf_layers must be positive ints")
        non_negative_int("warm_start_steps", self.warm_start_steps)
        if self.warm_start_teacher not in available_agents():
            raise ValueError(f"warm_start_teacher must be an agent of "
                             f"{available_agents()}, got {self.warm_start_teacher!r}")
        if self.warm_start_steps and self.algo != "ppo":
            raise ValueError("warm_start_steps needs algo='ppo'")
        non_negative_int("crossing_terrains", self.crossing_terrains)
        if self.max_wall_time_s is not None:
            positive("max_wall_time_s", self.max_wall_time_s)
        unknown = sorted(set(self.env_kwargs) - {f.name for f in fields(MarsTTAConfig)})
        if unknown:
            raise ValueError(f"unknown env_kwargs {unknown} (not MarsTTAConfig fields)")
        MarsTTAConfig.with_overrides(**self.env_kwargs)  # invalid env settings fail here

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _base_env(config: TrainConfig, stage: CurriculumStage, max_steps: int,
              **extra: Any) -> gym.Env:
    kwargs = {"terrain_size_m": config.terrain_size_m, **config.env_kwargs,
              "difficulty": stage.difficulty, "goal_distance_min_m": stage.goal_distance_min_m,
              "goal_distance_max_m": stage.goal_distance_max_m, **extra}
    if config.crossing_terrains:
        kwargs["task_family"] = "crossing"
    return gym.make("MarsTTA-v0", max_episode_steps=max_steps, **kwargs)


def make_train_env(config: TrainConfig, stage: CurriculumStage, monitor_path: str | None,
                   resume: bool = False, tasks: tuple[TrainingTask, ...] = ()) -> gym.Env:
    """One training env: ``Monitor(GoalShapingWrapper(CurriculumWrapper(MarsTTA-v0)))``,
    with ``GeodesicRewardWrapper`` round the curriculum when ``geodesic_reward`` (picklable
    factory; the monitored return is the shaped one); with ``tasks`` it replays them, their
    terrains kept in the env's terrain pool."""
    pool = len({t.terrain_seed for t in tasks})
    extra = {"terrain_pool": pool} if pool else {}
    env = CurriculumWrapper(_base_env(config, stage, config.max_episode_steps, **extra), stage,
                            config.episodes_per_terrain, tasks)
    if config.geodesic_reward:
        env = GeodesicRewardWrapper(env)
    env = GoalShapingWrapper(env, config.shaping)
    return Monitor(env, monitor_path, info_keywords=INFO_KEYWORDS, override_existing=not resume)


def make_eval_env(config: TrainConfig) -> gym.Env:
    """The held-out evaluation env: ``Monitor(SeedCycleWrapper(MarsTTA-v0))``, fresh
    terrains (``crossing`` tasks when training on them)."""
    env = _base_env(config, config.eval_stage, config.eval_max_episode_steps)
    return Monitor(SeedCycleWrapper(env, tuple(config.eval_seeds)), info_keywords=INFO_KEYWORDS)


class CurriculumCallback(BaseCallback):
    """Feeds finished training episodes to the :class:`Curriculum` and moves the envs on."""

    def __init__(self, curriculum: Curriculum, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.curriculum = curriculum

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info and self.curriculum.record(info.get("is_success", False)):
                stage = self.curriculum.stage
                self.training_env.env_method("set_stage", stage)
                if self.verbose:
                    print(f"curriculum: stage {self.curriculum.stage_index} {stage} "
                          f"at {self.num_timesteps} steps")
        self.logger.record("curriculum/stage", self.curriculum.stage_index)
        self.logger.record("curriculum/success_rate", self.curriculum.success_rate)
        return True


def export_trained(model: BaseAlgorithm, vec_norm: VecNormalize | None, path: Path,
                   env_config: MarsTTAConfig, metadata: dict[str, Any]) -> None:
    """:func:`export_policy` with the map patches' cell sizes of ``env_config``."""
    export_policy(model, vec_norm, path, env_config.map_patch_resolution_m, metadata,
                  env_config.wide_map_resolution_m)


class Checkpointer:
    """Saves what a resume and the agent need into ``out_dir/checkpoints``."""

    def __init__(self, out_dir: Path, curriculum: Curriculum, wall_before_s: float,
                 metadata: dict[str, Any], env_config: MarsTTAConfig) -> None:
        self.folder = out_dir / "checkpoints"
        self.env_config = env_config
        self.best = out_dir / "best" / "policy.pt"
        self.curriculum = curriculum
        self.wall_before_s = wall_before_s
        self.t0 = time.perf_counter()
        self.metadata = metadata

    def wall_time_s(self) -> float:
        return self.wall_before_s + time.perf_counter() - self.t0

    def _metadata(self, model: BaseAlgorithm) -> dict[str, Any]:
        return {**self.metadata, "timesteps": int(model.num_timesteps),
                "wall_time_s": round(self.wall_time_s(), 1),
                "curriculum_stage": self.curriculum.stage_index}

    def save(self, model: BaseAlgorithm) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        model.save(self.folder / "model.zip")
        vec_norm = model.get_vec_normalize_env()
        vec_norm.save(str(self.folder / "vecnormalize.pkl"))
        meta = self._metadata(model)
        export_trained(model, vec_norm, self.folder / "policy.pt", self.env_config, meta)
        (self.folder / "state.json").write_text(json.dumps(meta, indent=1))

    def save_best(self, model: BaseAlgorithm, mean_reward: float) -> None:
        meta = {**self._metadata(model), "eval_mean_reward": float(mean_reward)}
        export_trained(model, model.get_vec_normalize_env(), self.best, self.env_config, meta)


class TimedCheckpoint(BaseCallback):
    """Calls :meth:`Checkpointer.save` every ``every_s`` seconds and at the end; stops the
    training once the run's wall time passes ``max_wall_time_s`` (None: never)."""

    def __init__(self, checkpointer: Checkpointer, every_s: float,
                 max_wall_time_s: float | None = None) -> None:
        super().__init__()
        self.checkpointer = checkpointer
        self.every_s = float(every_s)
        self.max_wall_time_s = max_wall_time_s
        self._last = time.perf_counter()

    def _on_step(self) -> bool:
        if time.perf_counter() - self._last >= self.every_s:
            self.checkpointer.save(self.model)
            self._last = time.perf_counter()
        limit = self.max_wall_time_s
        return limit is None or self.checkpointer.wall_time_s() < limit

    def _on_training_end(self) -> None:
        self.checkpointer.save(self.model)


class ExportBest(BaseCallback):
    """``EvalCallback``'s ``callback_on_new_best``: exports the new best policy."""

    def __init__(self, checkpointer: Checkpointer) -> None:
        super().__init__()
        self.checkpointer = checkpointer

    def _on_step(self) -> bool:
        self.checkpointer.save_best(self.model, self.parent.best_mean_reward)
        return True


def _new_model(config: TrainConfig, venv: VecEnv) -> BaseAlgorithm:
    extractor = dict(features_extractor_class=MarsTTAExtractor)
    common = dict(learning_rate=config.learning_rate, gamma=config.gamma,
                  batch_size=config.batch_size, seed=config.seed, verbose=1, device="cpu")
    if config.algo == "ppo":
        return PPO("MultiInputPolicy", venv, n_steps=config.n_steps, n_epochs=config.n_epochs,
                   gae_lambda=config.gae_lambda, clip_range=config.clip_range,
                   ent_coef=config.ent_coef,
                   policy_kwargs={**extractor, "log_std_init": config.log_std_init,
                                  "net_arch": dict(pi=list(config.pi_layers),
                                                   vf=list(config.vf_layers))},
                   **common)
    return SAC("MultiInputPolicy", venv, buffer_size=config.buffer_size,
               learning_starts=config.learning_starts,
               policy_kwargs={**extractor, "net_arch": dict(pi=list(config.pi_layers),
                                                            qf=list(config.vf_layers))},
               **common)


def training_tasks(config: TrainConfig, path: Path) -> tuple[TrainingTask, ...]:
    """The run's ``crossing`` training tasks: read from ``path``, else drawn (on
    ``crossing_terrains`` terrains of each curriculum preset) and written there; none
    when ``crossing_terrains`` is 0."""
    if not config.crossing_terrains:
        return ()
    if path.is_file():
        return tuple(load_tasks(path)[0])
    kwargs = {"terrain_size_m": config.terrain_size_m, **config.env_kwargs}
    difficulties = tuple(dict.fromkeys(s.difficulty for s in config.curriculum.stages))
    tasks = draw_tasks(difficulties, config.crossing_terrains, config.tasks_per_terrain,
                       config.seed, kwargs)
    save_tasks(tasks, path, kwargs)
    return tuple(tasks)


def _logger_formats() -> list[str]:
    formats = ["stdout", "csv"]
    if importlib.util.find_spec("tensorboard") is not None:
        formats.append("tensorboard")
    return formats


def train(config: TrainConfig, out_dir: str | Path, resume: bool = False,
          metadata: dict[str, Any] | None = None) -> BaseAlgorithm:
    """Train until ``config.total_timesteps`` (counting the steps of a resumed run).

    ``resume``: continue from ``out_dir/checkpoints`` (model, normalisation statistics,
    curriculum stage, wall time) when it is there. ``metadata`` (e.g. the command line) is
    stored in the exported policies. Returns the trained model.
    """
    t_start = time.perf_counter()
    out = Path(out_dir)
    ckpt = out / "checkpoints"
    resuming = resume and (ckpt / "model.zip").is_file()
    state = json.loads((ckpt / "state.json").read_text()) if resuming else {}
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(config.to_json(), indent=1, default=str))
    torch.set_num_threads(config.torch_threads)
    curriculum = Curriculum(config.curriculum, int(state.get("curriculum_stage", 0)))
    (out / "logs").mkdir(exist_ok=True)
    tasks = training_tasks(config, out / "tasks.json")
    factories = [functools.partial(make_train_env, config, curriculum.stage,
                                   str(out / "logs" / f"monitor_{i}"), resuming, tasks)
                 for i in range(config.n_envs)]
    venv: VecEnv = SubprocVecEnv(factories) if config.subprocess else DummyVecEnv(factories)
    eval_venv = VecNormalize(DummyVecEnv([functools.partial(make_eval_env, config)]),
                             training=False, norm_reward=False, norm_obs_keys=list(NORM_OBS_KEYS))
    env_config = MarsTTAConfig.with_overrides(**config.env_kwargs)
    try:
        algo = ALGOS[config.algo]
        if resuming:
            venv = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv)
            model = algo.load(ckpt / "model.zip", env=venv, device="cpu")
        else:
            venv = VecNormalize(venv, gamma=config.gamma, norm_obs_keys=list(NORM_OBS_KEYS))
            model = _new_model(config, venv)
            if config.warm_start_steps:
                demos = collect_demonstrations(
                    functools.partial(make_train_env, config, curriculum.stage, None, False,
                                      tasks),
                    config.warm_start_teacher, config.warm_start_steps, config.warm_start_noise,
                    config.seed, workers=config.n_envs if config.subprocess else 1)
                mse = warm_start(model, demos, config.warm_start_epochs)
                print(f"warm start: mean action fit to {config.warm_start_teacher} on "
                      f"{len(demos)} steps, mse {mse:.4f}")
                # the warm start alone, to score beside the trained policy
                export_trained(model, venv, out / "warm_start" / "policy.pt", env_config,
                               {"algo": config.algo, "seed": config.seed, "warm_start": True,
                                "teacher": config.warm_start_teacher, "steps": len(demos),
                                **(metadata or {})})
        model.set_logger(configure(str(out / "logs" / f"run_{model.num_timesteps}"),
                                   _logger_formats()))
        meta = {"algo": config.algo, "seed": config.seed, **(metadata or {})}
        if "command" in state:  # a resumed run: all its commands
            new = meta.get("command")
            meta["command"] = state["command"] if new is None else f"{state['command']} && {new}"
        setup_s = time.perf_counter() - t_start  # env start-up and the warm start count too
        checkpointer = Checkpointer(out, curriculum,
                                    float(state.get("wall_time_s", 0.0)) + setup_s, meta,
                                    env_config)
        eval_cb = EvalCallback(eval_venv, callback_on_new_best=ExportBest(checkpointer),
                               n_eval_episodes=len(config.eval_seeds),
                               eval_freq=max(1, config.eval_every_steps // config.n_envs),
                               log_path=str(out / "eval"), deterministic=True, verbose=1)
        callbacks = CallbackList([CurriculumCallback(curriculum, verbose=1), eval_cb,
                                  TimedCheckpoint(checkpointer, config.checkpoint_every_s,
                                                  config.max_wall_time_s)])
        remaining = config.total_timesteps - model.num_timesteps
        if remaining > 0:
            model.learn(remaining, callback=callbacks, reset_num_timesteps=not resuming)
        else:
            checkpointer.save(model)
        return model
    finally:
        venv.close()
        eval_venv.close()
