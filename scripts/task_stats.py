"""What the task families ask of a planner: distance, sand and impassable ground on the
straight line, and the reset time, over the seeds of a suite split; and what the
feasibility check from perturbed starts with the navigator's margins rejects against the
check before it (hybrid A* at R_mr from the exact pose, no edge band).

    python scripts/task_stats.py [--suite v1] [--split dev] [--first N] [--terrains K]
                                 [--no-write]

Prints the tables and writes the "tasks" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchmd import machine_line, write_section  # noqa: E402

from marstta.bench import get_suite  # noqa: E402
from marstta.core.grid import GROUND, LABEL, GridMap  # noqa: E402
from marstta.envs import MarsTTAEnv  # noqa: E402
from marstta.envs.mars_env import MAX_TERRAIN_DRAWS, wheel_grounds  # noqa: E402
from marstta.envs.tasks import (  # noqa: E402
    MAX_FEASIBILITY_CHECKS,
    REFERENCE_EXPANSIONS,
    TASK_FAMILIES,
    ReferencePlan,
    TaskSampler,
    perturbed_starts,
)
from marstta.planners import PlannerParams, plan  # noqa: E402


def family_stats(family: str, difficulty: str, seeds: tuple[int, ...],
                 min_sand_m: float) -> dict[str, float]:
    """Shares and medians over one reset per seed (a fresh terrain each, up to the env's
    ``MAX_TERRAIN_DRAWS``); ``failed`` counts the resets that found no task at all."""
    env = MarsTTAEnv(difficulty=difficulty, task_family=family)
    dist, sand, blocked, trap, reset_s = [], [], [], [], []
    failed = 0
    try:
        for seed in seeds:
            t0 = time.perf_counter()
            try:
                env.reset(seed=seed)
            except ValueError:
                failed += 1
                continue
            reset_s.append(time.perf_counter() - t0)
            task = env.task
            dist.append(float(np.hypot(*(task.goal - task.start[:2]))))
            sand.append(task.sand_m)
            blocked.append(task.blocked_m)
            trap.append(task.trap_m)
    finally:
        env.close()
    sand_a, blocked_a = np.array(sand), np.array(blocked)
    return {"tasks": len(dist), "failed": failed, "distance_m": float(np.median(dist)),
            "trap_m": float(np.median(trap)),
            "over_sand": float(np.mean(sand_a > 0.0)),
            "over_min_sand": float(np.mean(sand_a >= min_sand_m)),
            "over_blocked": float(np.mean(blocked_a > 0.0)),
            "sand_m": float(np.median(sand_a)), "reset_s": float(np.median(reset_s))}


def old_check(env: MarsTTAEnv):
    """The feasibility check before issue 28: hybrid A* with reverse legs at R_mr from the
    exact pose, on the ground-truth cost without the edge band or the clearance band."""
    grid = env.ground_truth.grid
    params = PlannerParams(rover=env.rover, max_expansions=REFERENCE_EXPANSIONS,
                           max_time_s=900.0, allow_reverse=True,
                           goal_tolerance_m=env.config.goal_tolerance_m,
                           goal_tolerance_yaw_deg=180.0)

    def check(pose: np.ndarray, goal: np.ndarray) -> bool:
        try:
            return plan(grid, pose, goal, planner="hybrid_astar", params=params).ok
        except ValueError:
            return False
    return check


def feasibility_stats(family: str, difficulty: str, seeds: range) -> dict[str, int]:
    """Over the first :data:`MAX_FEASIBILITY_CHECKS` candidate tasks the sampler offers on
    the terrain of each seed: how many the old check admits, the new check from the
    exact pose, and the new check from every perturbed start."""
    env = MarsTTAEnv(difficulty=difficulty)
    counts = {"candidates": 0, "old": 0, "exact": 0, "new": 0}
    try:
        for seed in seeds:
            env.reset(seed=seed, options={"terrain_seed": seed})
            cfg, grid, t = env.config, env.ground_truth.grid, env.terrain
            grounds = GridMap.from_layers(t.resolution, t.origin, **{
                LABEL: t.labels, GROUND: wheel_grounds(t)})
            sampler = TaskSampler(grid, cfg.clearance_m, cfg.corridor_clearance_m, grounds)
            new = ReferencePlan(grid, env.rover, env.map_margin_m, cfg.goal_tolerance_m)
            old = old_check(env)
            offered: list[tuple[np.ndarray, np.ndarray]] = []
            try:  # a check that refuses all collects the candidates it is offered
                sampler.sample(np.random.default_rng(seed), cfg.crossing_distance_m,
                               cfg.edge_margin_m, family, cfg.crossing_min_sand_m,
                               feasible=lambda p, g, seen=offered: seen.append((p, g)) or False,
                               min_trap_m=cfg.hazard_min_trap_m, track_m=env.rover.track_m)
            except ValueError:
                pass
            for pose, goal in offered:
                counts["candidates"] += 1
                counts["old"] += old(pose, goal)
                exact = new(pose, goal)
                counts["exact"] += exact
                counts["new"] += exact and all(new(p, goal) for p in perturbed_starts(pose)[1:])
    finally:
        env.close()
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="v1")
    ap.add_argument("--split", default="dev")
    ap.add_argument("--first", type=int, default=None, help="only the split's first N seeds")
    ap.add_argument("--terrains", type=int, default=3,
                    help="terrains per family and difficulty for the feasibility table")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    machine = machine_line()
    suite = get_suite(args.suite)
    seeds = suite.seeds(args.split, args.first)
    min_sand = MarsTTAEnv().config.crossing_min_sand_m
    rows = ["| family | difficulty | tasks | resets without a task | median distance (m) | "
            f"line over sand | over >= {min_sand:g} m of sand | over impassable ground | "
            "median sand on the line (m) | median drift sand run (m) | median reset (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for family in TASK_FAMILIES:
        for difficulty in suite.difficulties:
            s = family_stats(family, difficulty, seeds, min_sand)
            rows.append(f"| {family} | {difficulty} | {s['tasks']} | {s['failed']} | "
                        f"{s['distance_m']:.1f} | {100 * s['over_sand']:.0f} % | "
                        f"{100 * s['over_min_sand']:.0f} % | {100 * s['over_blocked']:.0f} % | "
                        f"{s['sand_m']:.1f} | {s['trap_m']:.1f} | {s['reset_s']:.2f} |")
            print(rows[-1], flush=True)
    terrains = range(seeds[0], seeds[0] + args.terrains)
    feas = ["| family | difficulty | terrains | candidates | old check admits | new check, "
            "exact pose | new check, all 9 poses |", "|---|---|---|---|---|---|---|"]
    for family in ("crossing", "hazard"):
        for difficulty in suite.difficulties:
            c = feasibility_stats(family, difficulty, terrains)
            feas.append(f"| {family} | {difficulty} | {len(terrains)} | {c['candidates']} | "
                        f"{c['old']} | {c['exact']} | {c['new']} |")
            print(feas[-1], flush=True)
    first = "" if args.first is None else f" --first {args.first}"
    md = "\n".join([
        "## Task families",
        "",
        f"`python scripts/task_stats.py --suite {args.suite} --split {args.split}{first} "
        f"--terrains {args.terrains}`: one reset per seed of the suite's {args.split} split "
        f"({len(seeds)} seeds, a fresh 40 m terrain each, up to {MAX_TERRAIN_DRAWS} when one "
        "holds no task of the family), what the straight line from "
        "start to goal crosses on the ground-truth map (0.1 m), and the reset time "
        "(terrain generation, analysis, task drawing and, for `crossing` and `hazard`, the "
        "reference plans from the start and the 8 poses around it), one thread.",
        "",
        *rows,
        "",
        f"The feasibility check (issue 28): on the terrains of seeds {terrains[0]}-"
        f"{terrains[-1]}, the first {MAX_FEASIBILITY_CHECKS} candidate tasks the sampler "
        "offers per terrain, each checked by the check before issue 28 (hybrid A* with "
        "reverse legs at R_mr from the exact pose, no edge band) and by the new one "
        "(`ReferencePlan`: the navigator's planning radius, map-edge band and clearance "
        "cost; from the exact pose, and from it and the 8 poses of `perturbed_starts`, "
        "2 cm and 1 deg around it).",
        "",
        *feas,
        "",
        f"Machine: {machine}.",
    ])
    print(md)
    if not args.no_write:
        write_section("tasks", md)


if __name__ == "__main__":
    main()
