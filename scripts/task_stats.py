"""What the task families ask of a planner: distance, sand and impassable ground on the
straight line, and the reset time, over the seeds of a suite split.

    python scripts/task_stats.py [--suite v1] [--split dev] [--no-write]

Prints a table and writes the "tasks" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchmd import machine_line, write_section  # noqa: E402

from marstta.bench import get_suite  # noqa: E402
from marstta.envs import MarsTTAEnv  # noqa: E402
from marstta.envs.tasks import TASK_FAMILIES  # noqa: E402


def family_stats(family: str, difficulty: str, seeds: tuple[int, ...],
                 min_sand_m: float) -> dict[str, float]:
    """Shares and medians over one reset per seed (a fresh terrain each)."""
    env = MarsTTAEnv(difficulty=difficulty, task_family=family)
    dist, sand, blocked, reset_s = [], [], [], []
    try:
        for seed in seeds:
            t0 = time.perf_counter()
            env.reset(seed=seed)
            reset_s.append(time.perf_counter() - t0)
            task = env.task
            dist.append(float(np.hypot(*(task.goal - task.start[:2]))))
            sand.append(task.sand_m)
            blocked.append(task.blocked_m)
    finally:
        env.close()
    sand_a, blocked_a = np.array(sand), np.array(blocked)
    return {"tasks": len(seeds), "distance_m": float(np.median(dist)),
            "over_sand": float(np.mean(sand_a > 0.0)),
            "over_min_sand": float(np.mean(sand_a >= min_sand_m)),
            "over_blocked": float(np.mean(blocked_a > 0.0)),
            "sand_m": float(np.median(sand_a)), "reset_s": float(np.median(reset_s))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="v1")
    ap.add_argument("--split", default="dev")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    machine = machine_line()
    suite = get_suite(args.suite)
    seeds = suite.seeds(args.split)
    min_sand = MarsTTAEnv().config.crossing_min_sand_m
    rows = ["| family | difficulty | tasks | median distance (m) | line over sand | "
            f"over >= {min_sand:g} m of sand | over impassable ground | median sand on the "
            "line (m) | median reset (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for family in TASK_FAMILIES:
        for difficulty in suite.difficulties:
            s = family_stats(family, difficulty, seeds, min_sand)
            rows.append(f"| {family} | {difficulty} | {s['tasks']} | {s['distance_m']:.1f} | "
                        f"{100 * s['over_sand']:.0f} % | {100 * s['over_min_sand']:.0f} % | "
                        f"{100 * s['over_blocked']:.0f} % | {s['sand_m']:.1f} | "
                        f"{s['reset_s']:.2f} |")
            print(rows[-1], flush=True)
    md = "\n".join([
        "## Task families",
        "",
        f"`python scripts/task_stats.py --suite {args.suite} --split {args.split}`: one reset "
        f"per seed of the suite's {args.split} split ({len(seeds)} seeds, a fresh 40 m "
        "terrain each), what the straight line from start to goal crosses on the "
        "ground-truth map (0.1 m), and the reset time (terrain generation, analysis, task "
        "drawing and, for `crossing`, the reference plans), one thread.",
        "",
        *rows,
        "",
        f"Machine: {machine}.",
    ])
    print(md)
    if not args.no_write:
        write_section("tasks", md)


if __name__ == "__main__":
    main()
