"""Regenerate the frozen suite v2 (``assets/suites/v2.json``), or check it.

    python scripts/make_suite_v2.py [--check] [--out PATH] [--jobs N]

For each split, family (``crossing``, ``hazard``) and difficulty (``sand_field``,
``medium``), the env (default settings) resets on the terrains of consecutive seeds from
the group's first seed (:data:`FIRST_SEED`) and keeps the task it draws; a terrain with
no such task is skipped. Deterministic: the same code writes the same bytes. ``--check``
regenerates everything and compares it with the shipped file (every terrain and its
digest included) instead of writing. ``--jobs N`` draws N groups at a time (processes;
the same bytes).
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from multiprocessing import Pool
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from marstta.bench.suite import FrozenSuite, SuiteTask  # noqa: E402
from marstta.envs import MarsTTAEnv  # noqa: E402

FAMILIES = ("crossing", "hazard")
DIFFICULTIES = ("sand_field", "medium")
#: Tasks per family and difficulty: 10 to tune on, 25 to report (100 test episodes per
#: agent: a success rate within about +-10 points at 95 %).
SIZES = {"dev": 10, "test": 25}
#: The first terrain seed of each (split, family) group, apart from v1's seeds (10 000 +
#: and 20 000 +) and from each other.
FIRST_SEED = {("dev", "crossing"): 30_000, ("dev", "hazard"): 35_000,
              ("test", "crossing"): 40_000, ("test", "hazard"): 45_000}
#: A group gives up after this many seeds per task asked (a terrain preset that rarely
#: holds the family's tasks is a bug of the recipe, not a reason to loop; about 1 in 4
#: medium terrains holds a hazard task).
MAX_SEEDS_PER_TASK = 8
SUITE_FILE = Path(__file__).resolve().parents[1] / "assets" / "suites" / "v2.json"


def draw_group(group: tuple[str, str, str]) -> list[SuiteTask]:
    """The first ``SIZES[split]`` tasks the env draws on consecutive terrain seeds for
    ``group`` = (split, family, difficulty)."""
    split, family, difficulty = group
    t0 = time.perf_counter()
    env = MarsTTAEnv(difficulty=difficulty, task_family=family)
    first = FIRST_SEED[(split, family)]
    count = SIZES[split]
    tasks: list[SuiteTask] = []
    try:
        for seed in range(first, first + MAX_SEEDS_PER_TASK * count):
            try:
                env.reset(seed=seed, options={"terrain_seed": seed})
            except ValueError:  # this terrain holds no such task
                continue
            t = env.task
            tasks.append(SuiteTask(split, family, difficulty, seed,
                                   tuple(float(v) for v in t.start),
                                   tuple(float(v) for v in t.goal), env.terrain_sha256))
            if len(tasks) == count:
                print(f"{split} {family} {difficulty}: {count} tasks on seeds {first}-{seed} "
                      f"in {time.perf_counter() - t0:.0f} s", flush=True)
                return tasks
    finally:
        env.close()
    raise RuntimeError(f"{split} {family} {difficulty}: only {len(tasks)} of {count} tasks in "
                       f"{MAX_SEEDS_PER_TASK * count} seeds")


def make_suite(jobs: int = 1) -> FrozenSuite:
    groups = list(itertools.product(SIZES, FAMILIES, DIFFICULTIES))
    with Pool(jobs) as pool:
        drawn = pool.map(draw_group, groups, chunksize=1)
    return FrozenSuite("v2", 2, FAMILIES, DIFFICULTIES, tuple(t for g in drawn for t in g))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="compare with the shipped file instead of writing")
    ap.add_argument("--out", type=Path, default=SUITE_FILE)
    ap.add_argument("--jobs", type=int, default=1, help="groups drawn at a time")
    args = ap.parse_args()
    t0 = time.perf_counter()
    text = make_suite(args.jobs).to_json()
    print(f"generated in {time.perf_counter() - t0:.0f} s")
    if args.check:
        same = args.out.read_text(encoding="utf-8") == text
        print(f"{args.out}: {'identical' if same else 'DIFFERS from the regenerated suite'}")
        return 0 if same else 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
