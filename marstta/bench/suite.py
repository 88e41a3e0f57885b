"""Named, versioned benchmark suites: task family x difficulties x fixed seeds per split.

A suite fixes what is measured, so that results of different people and papers compare:
``marstta bench --suite v1 --split test`` runs the same episodes everywhere, and the
tables name the suite. Tune on ``dev``; report ``test``. A suite never changes once
published: a new selection is a new name (``v2``), never an edit of ``v1``.

Two kinds: a :class:`Suite` (``v1``) names seeds, and the env draws each task from its
seed, so its tasks follow the task sampler's code; a :class:`FrozenSuite` (``v2``) is a
file shipped in ``marstta.assets`` (``suites/v2.json``, written by
``scripts/make_suite_v2.py``) that lists every task: its family, difficulty, split,
terrain seed, start, goal and the terrain's digest
(:func:`marstta.envs.mars_env.terrain_sha256`); the env runs that start and goal and
refuses a terrain that hashes otherwise, so a code change that alters a frozen terrain
fails the episode (and the suite's test) instead of silently changing the benchmark.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from marstta.assets import asset_path

from .spec import EpisodeSpec, make_specs

#: The splits of a suite: tune on ``dev``, report ``test``.
SPLITS = ("dev", "test")
#: ``format`` and ``format_version`` of a frozen suite file.
SUITE_FORMAT = "marstta-suite"
SUITE_FORMAT_VERSION = 1


def check_split(split: Any) -> str:
    """``split`` when it is one of :data:`SPLITS`, else ``ValueError``."""
    if split not in SPLITS:
        raise ValueError(f"split must be 'dev' or 'test', got {split!r}")
    return split


def _env_with_family(name: str, env: dict[str, Any] | None, family: str) -> dict[str, Any]:
    """``env`` overrides with the suite's ``family`` (an override of it is refused)."""
    env = dict(env or {})
    if "task_family" in env:
        raise ValueError(f"suite {name} fixes the task family ({family})")
    env["task_family"] = family
    return env


@dataclass(frozen=True)
class Suite:
    """``task_family`` tasks on each of ``difficulties``, with ``dev`` and ``test`` seeds."""

    name: str
    version: int
    task_family: str
    difficulties: tuple[str, ...]
    dev: tuple[int, ...]
    test: tuple[int, ...]

    def seeds(self, split: str, first: int | None = None) -> tuple[int, ...]:
        """The seeds of ``split`` (``dev`` or ``test``); only its ``first`` ones when given
        (a prefix, so that a shorter run compares with the first seeds of a full one)."""
        seeds = self.dev if check_split(split) == "dev" else self.test
        if first is None:
            return seeds
        if not isinstance(first, int) or not 1 <= first <= len(seeds):
            raise ValueError(f"first must be an integer in [1, {len(seeds)}] for the {split} "
                             f"split, got {first!r}")
        return seeds[:first]

    def specs(self, agents: list[str], split: str, perception: str = "ground_truth",
              env: dict[str, Any] | None = None, first: int | None = None
              ) -> list[EpisodeSpec]:
        """Every episode of ``agents`` on ``split`` (its ``first`` seeds when given: the
        same episodes, under the same suite name, as those of a full run): difficulties
        in order, then seeds, agents fastest; ``env`` adds MarsTTAConfig overrides (not
        the task family)."""
        env = _env_with_family(self.name, env, self.task_family)
        return [spec for difficulty in self.difficulties
                for spec in make_specs(agents, list(self.seeds(split, first)),
                                       difficulty=difficulty, perception=perception, env=env,
                                       suite=f"{self.name}/{split}")]

    def describe(self, split: str, first: int | None = None) -> str:
        """One sentence naming the suite, its version and what it holds."""
        seeds = self.seeds(split, first)
        part = "" if first is None else f" (its first {first} seeds)"
        return (f"Suite {self.name} (version {self.version}), {split} split{part}: "
                f"{self.task_family} tasks on {', '.join(self.difficulties)}, seeds "
                f"{seeds[0]}-{seeds[-1]} ({len(seeds)} per difficulty).")


@dataclass(frozen=True)
class SuiteTask:
    """One frozen task: a ``family`` task of ``split`` on the ``difficulty`` terrain of
    ``seed``, from ``start`` (x, y in m, yaw in rad) to ``goal`` (x, y in m), on a terrain
    whose :func:`~marstta.envs.mars_env.terrain_sha256` is ``terrain_sha256``."""

    split: str
    family: str
    difficulty: str
    seed: int
    start: tuple[float, float, float]
    goal: tuple[float, float]
    terrain_sha256: str

    @classmethod
    def from_dict(cls, data: Any, where: str) -> SuiteTask:
        """The task of a suite file's entry ``data``; ``ValueError`` naming ``where``."""
        names = [f.name for f in cls.__dataclass_fields__.values()]
        if not isinstance(data, Mapping) or set(data) != set(names):
            got = sorted(data, key=str) if isinstance(data, Mapping) else type(data).__name__
            raise ValueError(f"{where} must hold exactly {names}, got {got}")
        try:
            start = tuple(float(v) for v in data["start"])
            goal = tuple(float(v) for v in data["goal"])
            seed = data["seed"]
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
            if len(start) != 3 or len(goal) != 2 or not all(map(math.isfinite, start + goal)):
                raise ValueError("start must be finite (x, y, yaw) and goal finite (x, y)")
            digest = data["terrain_sha256"]
            if not isinstance(digest, str) or len(digest) != 64:
                raise ValueError(f"terrain_sha256 must be 64 hex digits, got {digest!r}")
            for name in ("family", "difficulty"):
                if not isinstance(data[name], str):
                    raise ValueError(f"{name} must be a name, got {data[name]!r}")
            return cls(check_split(data["split"]), data["family"], data["difficulty"],
                       seed, start, goal, digest)  # type: ignore[arg-type]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None

    def reset_task(self) -> dict[str, Any]:
        """The task as an :class:`EpisodeSpec`'s ``task`` (reset options)."""
        return {"start": list(self.start), "goal": list(self.goal),
                "terrain_sha256": self.terrain_sha256}


@dataclass(frozen=True)
class FrozenSuite:
    """A suite whose every task is listed (:class:`SuiteTask`, in file order): per split,
    ``families`` x ``difficulties`` groups of tasks."""

    name: str
    version: int
    families: tuple[str, ...]
    difficulties: tuple[str, ...]
    tasks: tuple[SuiteTask, ...]

    def tasks_of(self, split: str, first: int | None = None) -> list[SuiteTask]:
        """The tasks of ``split``, family by family, difficulty by difficulty; with
        ``first``, only the first ``first`` of each group (a prefix, so that a shorter run
        compares with the first tasks of a full one)."""
        check_split(split)
        groups = [[t for t in self.tasks if (t.split, t.family, t.difficulty) == (split, f, d)]
                  for f in self.families for d in self.difficulties]
        if first is not None:
            size = min(len(g) for g in groups)
            if not isinstance(first, int) or isinstance(first, bool) or not 1 <= first <= size:
                raise ValueError(f"first must be an integer in [1, {size}] for the {split} "
                                 f"split, got {first!r}")
            groups = [g[:first] for g in groups]
        return [t for g in groups for t in g]

    def specs(self, agents: list[str], split: str, perception: str = "ground_truth",
              env: dict[str, Any] | None = None, first: int | None = None
              ) -> list[EpisodeSpec]:
        """Every episode of ``agents`` on the tasks of ``split`` (:meth:`tasks_of`),
        agents fastest; ``env`` adds MarsTTAConfig overrides (not the task family; one
        that changes the terrain makes its episodes fail the digest check)."""
        return [spec for t in self.tasks_of(split, first)
                for spec in make_specs(agents, [t.seed], difficulty=t.difficulty,
                                       perception=perception,
                                       env=_env_with_family(self.name, env, t.family),
                                       suite=f"{self.name}/{split}", task=t.reset_task())]

    def describe(self, split: str, first: int | None = None) -> str:
        """One sentence naming the suite, its version and what it holds, per family."""
        tasks = self.tasks_of(split, first)
        part = "" if first is None else f" (the first {first} tasks of each group)"
        groups = []
        for f in self.families:
            counts = [f"{sum((t.family, t.difficulty) == (f, d) for t in tasks)} on {d}"
                      for d in self.difficulties]
            groups.append(f"{f} tasks: {', '.join(counts)}")
        return (f"Suite {self.name} (version {self.version}, frozen tasks), {split} "
                f"split{part}: {'; '.join(groups)} ({len(tasks)} tasks).")

    def to_json(self) -> str:
        """The suite file's text: a header, then one task per line (deterministic)."""
        head = {"format": SUITE_FORMAT, "format_version": SUITE_FORMAT_VERSION,
                "name": self.name, "version": self.version, "families": list(self.families),
                "difficulties": list(self.difficulties)}
        lines = [json.dumps({**asdict(t), "start": list(t.start), "goal": list(t.goal)},
                            sort_keys=True) for t in self.tasks]
        body = json.dumps(head, sort_keys=True)[:-1]
        return body + ', "tasks": [\n' + ",\n".join(lines) + "\n]}\n"

    @classmethod
    def load(cls, path: str | Path) -> FrozenSuite:
        """Read a suite file written by :meth:`to_json`; ``ValueError`` naming the file
        and what is wrong with it."""
        path = Path(path)
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"suite file {path} is unreadable or not JSON: {exc}") from None
        if not isinstance(doc, dict) or doc.get("format") != SUITE_FORMAT:
            raise ValueError(f"suite file {path} is not a MarsTTA suite file")
        if doc.get("format_version") != SUITE_FORMAT_VERSION:
            raise ValueError(f"suite file {path} has format version "
                             f"{doc.get('format_version')!r}; this code reads "
                             f"{SUITE_FORMAT_VERSION}")
        keys = {"name", "version", "families", "difficulties", "tasks"}
        if keys - set(doc) or not isinstance(doc["tasks"], list):
            raise ValueError(f"suite file {path} lacks {sorted(keys - set(doc))} or a task list")
        tasks = tuple(SuiteTask.from_dict(t, f"suite file {path}, task {i}")
                      for i, t in enumerate(doc["tasks"]))
        try:
            suite = cls(str(doc["name"]), int(doc["version"]), tuple(map(str, doc["families"])),
                        tuple(map(str, doc["difficulties"])), tasks)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"suite file {path}: bad header: {exc}") from None
        stray = sorted({(t.family, t.difficulty) for t in tasks}
                       - {(f, d) for f in suite.families for d in suite.difficulties})
        if stray:
            raise ValueError(f"suite file {path} has tasks outside its families and "
                             f"difficulties: {stray}")
        return suite


#: The published suites.
SUITES: dict[str, Suite] = {
    "v1": Suite(name="v1", version=1, task_family="crossing",
                difficulties=("sand_field", "medium"),
                dev=tuple(range(10_000, 10_020)), test=tuple(range(20_000, 20_050))),
}


#: The published frozen suites: name -> file under ``marstta.assets``.
FROZEN_SUITES: dict[str, str] = {"v2": "suites/v2.json"}


@functools.cache
def _frozen(name: str) -> FrozenSuite:
    return FrozenSuite.load(asset_path(*FROZEN_SUITES[name].split("/")))


def get_suite(name: str) -> Suite | FrozenSuite:
    """The suite ``name``; ``ValueError`` naming the known ones otherwise (or what is
    wrong with a frozen suite's file)."""
    if name in FROZEN_SUITES:
        return _frozen(name)
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; known: {sorted({*SUITES, *FROZEN_SUITES})}")
    return SUITES[name]
