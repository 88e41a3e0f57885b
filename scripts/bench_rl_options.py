"""Benchmark the RL training options of MarsTTA-v0: the geodesic reward's field
(:func:`marstta.rl.geodesic.geodesic_field`, once per reset) on generated terrains, and env
steps per second with the 32-cell ``local_map`` alone and with the ``wide_map`` added,
alternated in one run.

    .venv/bin/python scripts/bench_rl_options.py [--steps 1000] [--no-write]

Writes the "rl_options" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as one training env

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from bench_env import bench_steps  # noqa: E402
from benchmd import machine_line, speed_probe_ms, write_section  # noqa: E402

import marstta  # noqa: E402, F401  (registers MarsTTA-v0)
from marstta.assets import terrain_preset  # noqa: E402
from marstta.envs import Terrain  # noqa: E402
from marstta.planners import PlannerParams  # noqa: E402
from marstta.rl.geodesic import GeodesicRewardWrapper, geodesic_field  # noqa: E402

#: Terrains of the field benchmark: (side m, preset); the training runs' 24 m and the
#: benchmark's 40 m.
FIELD_TERRAINS = ((24.0, "medium"), (40.0, "medium"), (40.0, "sand_field"))
#: The wide view measured: 32 cells of 0.8 m.
WIDE = {"wide_map_cells": 32, "wide_map_resolution_m": 0.8}


def bench_field(size_m: float, difficulty: str, resets: int) -> dict[str, float]:
    """Median time (ms) of :func:`geodesic_field` on the ground truth of ``resets`` seeded
    resets of a terrain pool of one ``difficulty`` terrain of side ``size_m``, and the mean
    reset time (ms) without and with :class:`GeodesicRewardWrapper`, after warm-ups."""
    kwargs = {"terrain_size_m": size_m, "difficulty": difficulty, "terrain_pool": 1}
    plain = gym.make("MarsTTA-v0", **kwargs)
    wrapped = GeodesicRewardWrapper(gym.make("MarsTTA-v0", **kwargs))
    for env in (plain, wrapped):
        env.reset(seed=0)  # builds the pooled terrain, compiles the kernels
    base = wrapped.unwrapped
    params = PlannerParams(rover=base.rover)
    field_s, plain_s, wrapped_s = [], [], []
    reached = []
    for seed in range(1, resets + 1):
        for env, out in ((plain, plain_s), (wrapped, wrapped_s)):
            t0 = time.perf_counter()
            env.reset(seed=seed)
            out.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        field = geodesic_field(base.ground_truth.grid, base.goal, base.map_margin_m, params)
        field_s.append(time.perf_counter() - t0)
        reached.append(field.reached.mean())
    shape = base.ground_truth.grid.shape
    plain.close()
    wrapped.close()
    return {"cells": shape[0] * shape[1], "shape": shape,
            "field_ms": 1e3 * float(np.median(field_s)), "reached": float(np.mean(reached)),
            "reset_ms": 1e3 * float(np.mean(plain_s)),
            "reset_geodesic_ms": 1e3 * float(np.mean(wrapped_s))}


def bench_views(terrain: Terrain, steps: int, rounds: int) -> dict[str, float]:
    """Env steps per second of the default observation and of the wide one, alternated
    over ``rounds`` rounds of ``steps`` steps each (the machine's load hits both alike)."""
    times = {"default": 0.0, "wide": 0.0}
    for r in range(rounds):
        for name, kwargs in (("default", {}), ("wide", WIDE)):
            times[name] += steps / bench_steps(terrain, steps, seed=r, **kwargs)["steps_per_s"]
    return {name: rounds * steps / t for name, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--resets", type=int, default=8)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    machine = machine_line()
    probe = speed_probe_ms()
    rows = ["| terrain | cost map (cells) | field (ms, median) | cells reached | "
            "reset, pooled (ms) | reset + field (ms) |", "|---|---|---|---|---|---|"]
    for size, difficulty in FIELD_TERRAINS:
        r = bench_field(size, difficulty, args.resets)
        rows.append(f"| {size:.0f} m {difficulty} | {r['shape'][0]} x {r['shape'][1]} | "
                    f"{r['field_ms']:.1f} | {100 * r['reached']:.0f} % | "
                    f"{r['reset_ms']:.0f} | {r['reset_geodesic_ms']:.0f} |")
    terrain = Terrain.load(str(terrain_preset("medium")))
    views = bench_views(terrain, args.steps, args.rounds)
    n, m = WIDE["wide_map_cells"], WIDE["wide_map_resolution_m"]
    view_rows = ["| observation | env steps per second, one core |", "|---|---|",
                 f"| `local_map` (2, 32, 32) (default) | {views['default']:.0f} |",
                 f"| `local_map` + `wide_map` (2, {n}, {n}) of {m} m cells "
                 f"(`wide_map_cells={n}`) | {views['wide']:.0f} |"]
    md = "\n".join([
        "## RL training options: the geodesic reward's field and the wide view",
        "",
        f"`.venv/bin/python scripts/bench_rl_options.py --steps {args.steps} --rounds "
        f"{args.rounds} --resets {args.resets}`. The field (`marstta.rl.geodesic`): the "
        f"planners' grid Dijkstra at the ground truth's resolution, with its edge band, "
        f"clearance band and fill, once per reset; timed alone (median over {args.resets} "
        f"seeded resets of a pool of one terrain, after a warm-up) and as the whole reset "
        f"with and without `GeodesicRewardWrapper` (mean).",
        "",
        *rows,
        "",
        f"Env steps on the medium preset ({terrain.size_m[0]:.0f} m), full throttle with "
        f"random steering (`bench_env.bench_steps`), the two observations alternated over "
        f"{args.rounds} rounds of {args.steps} steps:",
        "",
        *view_rows,
        "",
        f"Machine: {machine}; machine-speed probe (`benchmd.speed_probe_ms`, lower is "
        f"faster) {probe:.0f} ms.",
    ])
    print(md)
    if not args.no_write:
        write_section("rl_options", md)


if __name__ == "__main__":
    main()
