"""The ``marstta`` command line: one subcommand per job, each in its own small function."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from marstta.core.validation import parse_assignments
from marstta.tta.classifier import CLASSIFIER_MODES


def _positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def _add_demo(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main demo and write its pictures")
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    p.add_argument("--seed", type=int, default=3, help="terrain seed (default: 3)")
    p.add_argument("--classifier", default="learned", choices=CLASSIFIER_MODES,
                   help="labels of the Navcam map: the shipped network (default), the "
                        "ground truth (oracle) or none (geometry only)")

    def run(args: argparse.Namespace) -> int:
        from marstta.demo import run_demo

        for path in run_demo(args.out, seed=args.seed, classifier=args.classifier):
            print(f"wrote {path}")
        return 0

    p.set_defaults(func=run)


def _add_terrain(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("terrain", help="generate a procedural Mars terrain (.npz) and a preview")
    p.add_argument("--seed", type=int, default=0, help="terrain seed (default: 0)")
    p.add_argument("--difficulty", default="medium",
                   help="easy, medium, hard or sand_field (default: medium)")
    p.add_argument("--size", type=float, default=40.0, help="side in metres (default: 40)")
    p.add_argument("--resolution", type=float, default=0.02,
                   help="cell side in metres (default: 0.02)")
    p.add_argument("--out", default="terrain.npz", help="terrain file (default: terrain.npz)")
    p.add_argument("--png", default=None, help="also write a PNG preview here")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a generation parameter, e.g. --set sand_fraction=0.2")

    def run(args: argparse.Namespace) -> int:
        from marstta.envs import generate_terrain
        from marstta.viz.terrain_preview import save_preview

        overrides = parse_assignments(args.set, "--set")
        terrain = generate_terrain(args.seed, size_m=args.size, resolution=args.resolution,
                                   difficulty=args.difficulty, **overrides)
        terrain.save(args.out)
        print(f"wrote {args.out}")
        if args.png:
            print(f"wrote {save_preview(terrain, args.png)}")
        shares = ", ".join(f"{k} {100 * v:.1f}%"
                           for k, v in terrain.class_fractions().items() if v > 0)
        print(f"{terrain.shape[0]} x {terrain.shape[1]} cells; {shares}")
        return 0

    p.set_defaults(func=run)


def _add_bench(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="score agents on held-out terrains (local pool or Ray)")
    p.add_argument("--agents", default="hybrid_gep,hybrid_geom,astar_gep,astar_geom,straight",
                   help="comma-separated agent names (see --list-agents)")
    p.add_argument("--seeds", default=None,
                   help="'A:B' (half-open), 'A,B,C' or a mix (default: 100:110)")
    p.add_argument("--difficulty", default=None,
                   help="terrain preset of every episode (default: medium)")
    p.add_argument("--suite", default=None,
                   help="a named suite (marstta.bench.SUITES, e.g. v1): its task family, "
                        "difficulties and seeds, instead of --tasks/--difficulty/--seeds")
    p.add_argument("--split", default=None, help="split of the --suite: dev (default) or test")
    p.add_argument("--suite-seeds", type=_positive_int, default=None, metavar="N",
                   help="only the first N seeds of the --split per difficulty (a prefix of "
                        "the fixed list: the same episodes as in a full run)")
    p.add_argument("--tasks", default=None,
                   help="task family: any (default) or crossing (15-30 m, over sand)")
    p.add_argument("--perception", default="ground_truth",
                   help="map the planners use: ground_truth or navcam")
    p.add_argument("--classifier", default=None, choices=CLASSIFIER_MODES,
                   help="labels of the Navcam map (with --perception navcam; default oracle)")
    p.add_argument("--workers", type=_positive_int, default=1, help="local worker processes")
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="run the episodes as Ray tasks (no ADDRESS: a local Ray instance)")
    p.add_argument("--out", default="results", help="results folder (resumed if it exists)")
    p.add_argument("--rerun-stale", action="store_true",
                   help="rerun the stored episodes of other code (default: refuse them)")
    p.add_argument("--env", action="append", default=[], metavar="NAME=VALUE",
                   help="MarsTTAConfig override for every episode, e.g. goal_tolerance_m=0.8 "
                        "or 'rover={\"max_speed_mps\": 0.2}'")
    p.add_argument("--plot-seeds", default="", help="seeds whose paths are plotted")
    p.add_argument("--list-agents", action="store_true", help="print the agent names and exit")

    def run(args: argparse.Namespace) -> int:
        from pathlib import Path

        from marstta.bench import aggregate, get_suite, make_specs, parse_seeds, run_benchmark
        from marstta.bench.report import markdown_table, write_report
        from marstta.nav.agents import available_agents
        from marstta.viz.bench_plots import plot_paths, write_plots

        if args.list_agents:
            print("\n".join(available_agents()))
            return 0
        agents = [a.strip() for a in args.agents.split(",") if a.strip()]
        unknown = sorted(set(agents) - set(available_agents()))
        if unknown or not agents:
            named = f"unknown agents {unknown}" if unknown else f"no agent in {args.agents!r}"
            raise ValueError(f"--agents: {named}; available: {available_agents()}")
        plot_seeds = parse_seeds(args.plot_seeds) if args.plot_seeds else []
        from marstta.envs.config import MarsTTAConfig

        env = parse_assignments(args.env, "--env")
        if args.classifier is not None:
            env["classifier"] = args.classifier
        if args.tasks is not None:
            env["task_family"] = args.tasks
        if args.suite is not None:
            if any(v is not None for v in (args.seeds, args.difficulty, args.tasks)):
                raise ValueError("--suite fixes the tasks, difficulties and seeds: drop "
                                 "--tasks, --difficulty and --seeds")
            suite = get_suite(args.suite)
            split = "dev" if args.split is None else args.split
            specs = suite.specs(agents, split, perception=args.perception, env=env,
                                first=args.suite_seeds)
            print(suite.describe(split, args.suite_seeds))
        else:
            if args.suite_seeds is not None or args.split is not None:
                raise ValueError("--split and --suite-seeds need --suite")
            seeds = "100:110" if args.seeds is None else args.seeds
            specs = make_specs(agents, parse_seeds(seeds),
                               difficulty="medium" if args.difficulty is None else args.difficulty,
                               perception=args.perception, env=env)
        # bad settings fail here, not once per episode inside the workers
        for difficulty in sorted({s.difficulty for s in specs}):
            MarsTTAConfig.with_overrides(difficulty=difficulty, perception=args.perception,
                                         **specs[0].env)
        out = Path(args.out)
        records = run_benchmark(specs, out, workers=args.workers, ray_address=args.ray,
                                rerun_stale=args.rerun_stale)
        paths = write_report(records, out) + write_plots(records, out)
        for seed in plot_seeds:
            for difficulty in sorted({s.difficulty for s in specs}):
                of_seed = [r for r in records if r["spec"]["seed"] == seed
                           and r["spec"]["difficulty"] == difficulty]
                if of_seed:
                    name = f"paths_seed{seed}" + ("" if args.suite is None else f"_{difficulty}")
                    paths.append(plot_paths(of_seed, out / f"{name}.png"))
        print(markdown_table(aggregate(records)))
        for path in paths:
            print(f"wrote {path}")
        return 0

    p.set_defaults(func=run)


def _add_board(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("board", help="write the results board: a static site of benchmark "
                                     "results that opens from disk")
    p.add_argument("results", nargs="+", metavar="RESULTS_DIR",
                   help="results folders of marstta bench (their --out)")
    p.add_argument("--out", default="out/board", help="site folder (default: out/board)")

    def run(args: argparse.Namespace) -> int:
        from marstta.board import build_board

        built = build_board(args.results, args.out)
        print(f"{built['episodes']} episodes, {built['tasks']} tasks, {built['rows']} "
              f"leaderboard rows; {built['skipped']} files skipped")
        print(f"wrote {built['index']} (open it in a browser)")
        return 0

    p.set_defaults(func=run)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="marstta", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    _add_demo(sub)
    _add_bench(sub)
    _add_terrain(sub)
    _add_board(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``marstta`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as exc:  # bad input reported at the boundary, without a traceback
        print(f"marstta {args.command}: error: {exc}")
        return 2
    except OSError as exc:  # a full disk, a folder it may not write: no traceback either
        print(f"marstta {args.command}: error: {exc}")
        return 1
