"""Write docs/results.md from benchmark runs: the headline experiment, the closed-loop
Table 4 analog and the Figure 6 ablation in numbers.

Reproduce the runs first (the folders are resumed if they exist):

    marstta bench --agents hybrid_gep,hybrid_geom,astar_gep,astar_geom,straight \\
        --seeds 100:120 --difficulty sand_field --workers 2 --out results/sand_field \\
        --plot-seeds 100,101,102,103
    marstta bench --agents hybrid_gep,astar_gep,hybrid_geom,astar_geom --seeds 200:215 \\
        --difficulty medium --workers 2 --out results/medium --plot-seeds 200,201
    marstta bench --agents ppo,straight --seeds 900:910 --difficulty easy --workers 2 \
        --out results/rl_easy
    python scripts/results_report.py
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np
from benchmd import machine_line

from marstta.assets import asset_path, terrain_preset
from marstta.bench.report import markdown_table
from marstta.bench.runner import load_results
from marstta.bench.stats import aggregate
from marstta.envs import Terrain
from marstta.rl.agent import SHIPPED_POLICY
from marstta.rl.policy_io import load_policy
from marstta.tta import TerrainClass, TTAParams, gep_cost, terrain_features

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "results.md"
IMG = ROOT / "docs" / "img"


def copy_plots(run: Path, name: str) -> list[str]:
    """Copy a run's plots into docs/img; returns Markdown image lines."""
    lines = []
    for png in sorted(run.glob("*.png")):
        target = IMG / f"results_{name}_{png.name}"
        shutil.copyfile(png, target)
        lines.append(f"![{name}: {png.stem}](img/{target.name})")
    return lines


def entrapments(records: list[dict]) -> str:
    """One sentence: how often the geometry-only and the GEP agents were entrapped."""
    def count(suffix: str) -> tuple[int, int]:
        mine = [r for r in records if r["spec"]["agent"].endswith(suffix)]
        return sum(r.get("outcome") == "entrapped" for r in mine), len(mine)

    (g, ng), (s, ns) = count("_geom"), count("_gep")
    return (f"Sand entrapments: geometry-only planners {g} of {ng} episodes, GEP planners "
            f"{s} of {ns}. Geometry alone rates sand as good ground and drives into it; the "
            "GEP planners plan around it. Entrapments of a GEP planner are most likely corner "
            "cuts: the rover, with its 5 m turning radius, cannot follow a classical A* grid "
            "path exactly (not checked episode by episode).")


def table4(records: list[dict]) -> str:
    """A* GEP vs hybrid A* GEP on the seeds both reached: length, time, change."""
    by = {(r["spec"]["agent"], r["spec"]["seed"]): r for r in records}
    seeds = sorted({s for a, s in by if a == "hybrid_gep"})
    both = [s for s in seeds if by.get(("astar_gep", s), {}).get("success")
            and by.get(("hybrid_gep", s), {}).get("success")]
    if not both:
        return "No seed was reached by both A* GEP and hybrid A* GEP.\n"
    rows = []
    for key, label in (("time_to_goal_s", "Time to goal (sim s)"),
                       ("path_length_m", "Length of path driven (m)"),
                       ("collisions", "Collisions")):
        a = np.mean([by[("astar_gep", s)][key] for s in both])
        h = np.mean([by[("hybrid_gep", s)][key] for s in both])
        change = f"{100 * (h - a) / a:+.1f}" if a else "n/a"
        rows.append(f"| {label} | {a:.2f} | {h:.2f} | {change} |")
    return (f"Means over the {len(both)} seeds that both agents completed "
            f"({', '.join(map(str, both))}).\n\n"
            "| | A* GEP | hybrid A* GEP (the paper's method) | change (%) |\n|---|---|---|---|\n"
            + "\n".join(rows) + "\n")


def ablation() -> str:
    """Figure 6 in numbers: what geometry alone and TTA-GEP forbid, on the presets."""
    rows = []
    for name in ("easy", "medium", "sand_field", "hard"):
        t = Terrain.load(terrain_preset(name)).resample(0.1)
        p = TTAParams()
        f = terrain_features(t.height, t.resolution, params=p)
        geo, gep = gep_cost(f, None, p), gep_cost(f, t.labels, p)
        sand = t.labels == TerrainClass.SAND
        rows.append(
            f"| {name} | {100 * sand.mean():.1f} | {100 * (geo >= 1).mean():.1f} | "
            f"{100 * (gep >= 1).mean():.1f} | {100 * (geo[sand] < 1).mean():.1f} | "
            f"{100 * (gep[sand] < 1).mean():.1f} |")
    return ("| preset (24 m at 0.1 m) | sand (% of cells) | impassable, geometry only (%) "
            "| impassable, TTA-GEP (%) | sand rated passable, geometry only (%) "
            "| sand rated passable, TTA-GEP (%) |\n|---|---|---|---|---|---|\n"
            + "\n".join(rows) + "\n")


def rl_intro() -> str:
    """The RL section's first sentence, the training read from the shipped policy's metadata."""
    _, _, meta = load_policy(asset_path(SHIPPED_POLICY))
    return (f"The shipped PPO policy (`assets/ppo_marstta.pt`, `docs/rl.md`: a behaviour clone "
            f"of the straight controller, then {meta['timesteps'] / 1000:.0f} k PPO steps, "
            f"{meta['wall_time_s'] / 60:.0f} minutes of training in all on the shared 2-core "
            "machine) beside the straight-to-goal baseline on the same episodes.")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sand", type=Path, default=ROOT / "results" / "sand_field")
    ap.add_argument("--medium", type=Path, default=ROOT / "results" / "medium")
    ap.add_argument("--rl", type=Path, default=ROOT / "results" / "rl_easy")
    args = ap.parse_args()
    IMG.mkdir(parents=True, exist_ok=True)
    sand, medium, rl = (load_results(args.sand), load_results(args.medium),
                        load_results(args.rl))
    text = [
        "# Results",
        "",
        "Closed-loop runs of `MarsTTA-v0`: each agent drives the rover through the MuJoCo "
        "physics (Bekker/Wong wheel-soil model on sand) from the same start to the same goal "
        "of every seed; perception is the ground-truth map unless stated. Intervals are 95% "
        "(Wilson for rates, Student t for means). SPL weights success by the ratio of the "
        "shortest feasible path to the distance driven.",
        "",
        f"Machine: {machine_line()}. Regenerate with the commands at the top of "
        "`scripts/results_report.py`.",
        "",
        "## Headline: sand-rich terrains (`sand_field`, seeds 100-119)",
        "",
        entrapments(sand) if sand else "",
        "",
        markdown_table(aggregate(sand)) if sand else "(not run)",
        "",
        *copy_plots(args.sand, "sand_field"),
        "",
        "## Table 4 analog in closed loop (`medium`, seeds 200-214)",
        "",
        "The paper's Table 4 compares A* with its hybrid A* on one cost map, offline. Here "
        "both plan on the TTA-GEP cost and the rover drives the result; time is simulated "
        "time to the goal.",
        "",
        table4(medium) if medium else "(not run)",
        "",
        markdown_table(aggregate(medium)) if medium else "",
        "",
        *copy_plots(args.medium, "medium"),
        "",
        "## The RL baseline (`easy`, seeds 900-909)",
        "",
        rl_intro(),
        "",
        markdown_table(aggregate(rl)) if rl else "(not run)",
        "",
        "## Figure 6 ablation in numbers",
        "",
        "Share of the map each analysis forbids on the shipped presets (window 0.5 m, "
        "Table 3 thresholds), and how the sand is rated:",
        "",
        ablation(),
    ]
    DOC.write_text("\n".join(text) + "\n")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
