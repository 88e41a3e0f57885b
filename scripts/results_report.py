"""Write docs/results.md from the runs of benchmark suite v2: the mission's chain (Navcam
and the learned classifier) as the headline, the ground-truth map beside it, the targets,
why episodes end, the paper's forward-only planner, the Table 4 analog in closed loop
and the Figure 6 ablation. Every sentence with a number is computed here from the
records.

Reproduce the runs into fresh folders (a folder is resumed if it exists; records of
other code are refused):

    marstta bench --suite v2 --split test --suite-seeds 3 --perception navcam \\
        --classifier learned --workers 2 --out results/v2_navcam --agents hybrid_gep
    marstta bench --suite v2 --split test --suite-seeds 10 --workers 2 \\
        --out results/v2_truth \\
        --agents hybrid_gep,hybrid_gep_fwd,astar_gep,hybrid_geom,straight
    marstta bench --suite v2 --split test --suite-seeds 10 --workers 2 \\
        --out results/v2_rl --agents ppo,ppo_bc,straight,hybrid_gep
    for d in sand_field medium; do
        marstta bench --tasks crossing --seeds 60000:60010 --difficulty $d --workers 2 \\
            --out results/fresh_$d --agents hybrid_gep,straight; done
    python scripts/results_report.py

The RL agents (the shipped policy and its warm start) are scored in their own runs, so that
a new policy needs only those: their records in the planners' folders are left out.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from benchmd import machine_line

from marstta.assets import asset_path, terrain_preset
from marstta.bench.report import markdown_table
from marstta.bench.results import (
    failure_table,
    forward_only,
    headline,
    of,
    per_difficulty,
    perception_cost,
    rate_text,
    replan_table,
    rl_targets,
    scope,
    table4,
    targets_table,
)
from marstta.bench.runner import load_results
from marstta.bench.stats import aggregate
from marstta.envs import DIFFICULTIES, Terrain
from marstta.envs.soils import MARS_SOIL, SAND_KINDS
from marstta.rl.agent import SHIPPED_POLICY, SHIPPED_WARM_START
from marstta.rl.policy_io import load_policy
from marstta.tta import TerrainClass, TTAParams, gep_cost, terrain_features

ROOT = Path(__file__).resolve().parent.parent
NAVCAM_NOT_RUN = ("Not run for this revision: its folder holds no records. The wall time "
                  "of a Navcam episode on this machine is measured in `docs/benchmarks.md` "
                  "(section navcam); the command at the top of this script runs it.")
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


def rl_note(rl: list[dict], rl_navcam: list[dict]) -> list[str]:
    """The RL baseline: its training, read from the shipped policy, its score beside the
    warm start alone, straight-to-goal and the TTA-GEP planner, and its targets."""
    _, _, meta = load_policy(asset_path(SHIPPED_POLICY))
    _, _, warm = load_policy(asset_path(SHIPPED_WARM_START))
    if not of(rl, "ppo"):
        return ["(not run: its folder holds no ppo records)"]
    out = [f"The shipped PPO policy (`assets/{SHIPPED_POLICY}`, `docs/rl.md`, command in "
           f"its record: `{meta.get('command', '?')}`): a behaviour clone of "
           f"`{warm.get('teacher', '?')}` on {warm.get('steps', 0)} env steps "
           f"(`assets/{SHIPPED_WARM_START}`, the agent `ppo_bc`), then PPO to "
           f"{meta['timesteps'] / 1000:.0f} k steps, {meta['wall_time_s'] / 60:.0f} minutes "
           f"of training on the 2-core machine, warm start included, on `crossing` tasks of "
           f"training terrains (never a benchmark terrain). {scope(rl)}",
           "", "On the ground-truth map:", "", markdown_table(aggregate(rl)), "",
           rl_targets(rl), "",
           f"The warm start alone (`ppo_bc`) reached the goal in "
           f"{rate_text(of(rl, 'ppo_bc'), 'success')} and was entrapped in "
           f"{rate_text(of(rl, 'ppo_bc'), 'entrapped')}; PPO's part is the difference to "
           f"`ppo`'s {rate_text(of(rl, 'ppo'), 'success')} and "
           f"{rate_text(of(rl, 'ppo'), 'entrapped')}."]
    if of(rl_navcam, "ppo"):
        out += ["", "With the Navcam map and the learned classifier (the planners' Navcam "
                "episodes are in the headline section):", "", scope(rl_navcam),
                "", markdown_table(aggregate(rl_navcam)), "", rl_targets(rl_navcam)]
    else:
        out += ["", "With the Navcam map and the learned classifier: " + NAVCAM_NOT_RUN]
    return out


def soil_note() -> str:
    """Which wheel-soil model the numbers rest on, from the soil table itself."""
    kinds = "; ".join(f"{k}: {SAND_KINDS[k].sources['pressure-sinkage']}" for k in SAND_KINDS)
    weights = ", ".join(
        f"{name} " + "/".join(f"{w:g}" for w in DIFFICULTIES[name].sand_kind_weights)
        for name in ("medium", "sand_field"))
    return (f"Soil model: the Wong-Reece rigid wheel (`envs/wheel_stress.py`) applied to "
            f"each wheel at every physics step from its measured slip, slip angle and load "
            f"(`envs/terramechanics.py`, issue 19): sinkage, thrust, motion resistance, "
            f"lateral force and torque; entrapment is the rover not moving while its wheels "
            f"spin. Soil is {MARS_SOIL.name} ({MARS_SOIL.sources['pressure-sinkage']}; "
            f"friction {MARS_SOIL.friction_deg:g} deg), wheel tracks the same compacted; "
            f"bedrock, rocks and ridges are rigid. Sand kinds: {kinds}. Each sand patch "
            f"draws its kind from the terrain seed, with weights ({'/'.join(SAND_KINDS)}) "
            f"{weights}. The model's validation (single wheel, slopes, sand strips) is "
            f"`docs/benchmarks.md`, section soil.")


#: The agents of the RL section, scored in its own runs.
RL_AGENTS = ("ppo", "ppo_bc")


def without_rl(records: list[dict]) -> list[dict]:
    """``records`` less the RL agents' (a planners' run may hold an older policy's)."""
    return [r for r in records if r["spec"]["agent"] not in RL_AGENTS]


def section(title: str, *body: str) -> list[str]:
    """A Markdown section of the non-empty ``body`` parts."""
    return [f"## {title}", "", *[b for part in body if part for b in (part, "")]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--navcam", type=Path, default=ROOT / "results" / "v2_navcam")
    ap.add_argument("--truth", type=Path, default=ROOT / "results" / "v2_truth")
    ap.add_argument("--rl", type=Path, default=ROOT / "results" / "v2_rl",
                    help="the RL baseline's run (ppo, ppo_bc, straight, hybrid_gep)")
    ap.add_argument("--rl-navcam", type=Path, default=ROOT / "results" / "v2_rl_navcam")
    ap.add_argument("--fresh", type=Path, nargs="*",
                    default=[ROOT / "results" / f"fresh_{d}" for d in ("sand_field", "medium")],
                    help="runs on fresh seeds, drawn by the env (never tuned on)")
    ap.add_argument("--table4-tasks", type=int, default=10,
                    help="tasks of the closed-loop Table 4 analog")
    args = ap.parse_args()
    IMG.mkdir(parents=True, exist_ok=True)
    navcam, truth = (without_rl(load_results(p)) for p in (args.navcam, args.truth))
    rl = load_results(args.rl) if args.rl.is_dir() else []
    rl_navcam = load_results(args.rl_navcam) if args.rl_navcam.is_dir() else []
    fresh = [r for p in args.fresh if p.is_dir() for r in load_results(p)]
    if not truth:
        raise SystemExit(f"no records in {args.truth}: run the commands of this script first")
    text = [
        "# Results",
        "",
        "Closed-loop runs of `MarsTTA-v0` on benchmark suite v2 (frozen tasks shipped as "
        "data, `assets/suites/v2.json`: `crossing` tasks, start and goal 15-30 m apart "
        "across sand, and `hazard` tasks, whose straight line entraps or rolls the rover; a "
        "rover path from perturbed starts verified when each task was drawn): each agent "
        "drives the rover through the MuJoCo physics "
        "from the same start to the same goal of every task. Intervals are 95 % (Wilson "
        "for rates, Student t for means). SPL weights success by the ratio of the "
        "shortest feasible path to the distance driven. Every episode is counted under "
        "one outcome.",
        "",
        f"Machine: {machine_line()}. Regenerate with the commands at the top of "
        "`scripts/results_report.py`.",
        "",
        soil_note(),
        "",
        *section("Targets", targets_table(navcam, truth),
                 "An episode's wall time is measured in its benchmark worker, beside the "
                 "run's other workers; one episode alone on one core is measured by "
                 "`scripts/bench_episode.py` (`docs/benchmarks.md`, section episode)."),
        *section("Headline: the Navcam map with the learned classifier",
                 scope(navcam) if navcam else NAVCAM_NOT_RUN,
                 headline(navcam, "With the Navcam map and the learned classifier") if navcam
                 else "",
                 markdown_table(aggregate(navcam)) if navcam else "",
                 per_difficulty(navcam) if navcam else "",
                 *copy_plots(args.navcam, "navcam")),
        *section("Beside it: the ground-truth map", scope(truth),
                 headline(truth, "On the ground-truth map"),
                 markdown_table(aggregate(truth)), per_difficulty(truth),
                 *copy_plots(args.truth, "truth")),
        *section("On fresh seeds (never tuned on)",
                 "`crossing` tasks the env draws from seeds no suite holds, ground truth:"
                 if fresh else "Not run: no records in the fresh-seed folders.",
                 scope(fresh) if fresh else "", markdown_table(aggregate(fresh)) if fresh
                 else "", per_difficulty(fresh) if fresh else ""),
        *section("What the Navcam chain costs (same tasks)",
                 perception_cost(navcam, truth) if navcam else NAVCAM_NOT_RUN),
        *section("Why the TTA-GEP planners failed, episode by episode",
                 "Each episode of `hybrid_gep` and `astar_gep` that did not reach the goal, "
                 "with the last entry of its replan record (the other agents' outcomes are "
                 "counted in the tables above). With the Navcam map:" if navcam else "",
                 failure_table(navcam) if navcam else "", "On the ground-truth map:",
                 failure_table(truth)),
        *section("Why the navigators planned, and how they recovered",
                 "From the replan record of every episode (`replan_events`: reason, "
                 "result and planner mode of each plan; `marstta.nav.navigator`), ground "
                 "truth:", replan_table(truth),
                 "With the Navcam map:" if navcam else "",
                 replan_table(navcam) if navcam else ""),
        *section("The paper's forward-only planner", forward_only(truth)),
        *section("Table 4 analog: offline and in closed loop", table4(truth, args.table4_tasks)),
        *section("The RL baseline", *rl_note(rl, rl_navcam)),
        *section("Figure 6 ablation in numbers",
                 "Share of the map each analysis forbids on the shipped presets (window "
                 "0.5 m, Table 3 thresholds), and how the sand is rated:", ablation()),
    ]
    DOC.write_text("\n".join(text).rstrip() + "\n")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
