"""Wall time of one closed-loop episode of the paper's method on a medium terrain.

A 25 m start-to-goal task (``goal_distance_min_m`` = 24, ``max`` = 26) on a 40 m
medium terrain; hybrid A* on the TTA-GEP cost, with the ground-truth map and with
Navcam perception. Prints a table and writes the "episode" section of
docs/benchmarks.md.

    python scripts/bench_episode.py [--seeds 0,1,2]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from benchmd import machine_line, write_section  # noqa: E402

from marstta.bench import EpisodeSpec, parse_seeds  # noqa: E402
from marstta.bench.episode import run_episode  # noqa: E402

TASK = {"goal_distance_min_m": 24.0, "goal_distance_max_m": 26.0}
TARGETS_S = {"ground_truth": 60.0, "navcam": 300.0}
COLUMNS = ("perception", "seed", "start-goal (m)", "outcome", "driven (m)", "sim time (s)",
           "planning (s)", "wall (s)", "real-time factor", "target met")
HEADER = "| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    run_episode(EpisodeSpec(agent="hybrid_gep", seed=seeds[0], env=TASK))  # JIT warm-up
    rows = []
    for perception in ("ground_truth", "navcam"):
        for seed in seeds:
            spec = EpisodeSpec(agent="hybrid_gep", seed=seed, perception=perception, env=TASK)
            t0 = time.perf_counter()
            r = run_episode(spec)
            wall = time.perf_counter() - t0
            rows.append(
                f"| {perception} | {seed} | {r['straight_line_m']:.1f} | {r['outcome']} | "
                f"{r['path_length_m']:.1f} | {r['sim_time_s']:.0f} | {r['planning_time_s']:.1f} | "
                f"{wall:.1f} | {r['sim_time_s'] / wall:.1f} | "
                f"{'yes' if wall <= TARGETS_S[perception] else 'no'} |")
            print(rows[-1], flush=True)
    table = "\n".join(rows)
    md = f"""## Closed-loop episode (issue 8)

Command: `python scripts/bench_episode.py --seeds {args.seeds}`. Machine: {machine_line()};
one thread. Agent `hybrid_gep` (hybrid A* on TTA-GEP), medium terrain 40 m at 0.05 m,
start-goal distance 24-26 m; Navcam perception maps a 512 x 512 pair every 5 control
steps (1 s). Targets: ground truth <= {TARGETS_S['ground_truth']:.0f} s wall, Navcam
<= {TARGETS_S['navcam']:.0f} s wall per episode.

{HEADER}
{table}
"""
    write_section("episode", md)


if __name__ == "__main__":
    main()
