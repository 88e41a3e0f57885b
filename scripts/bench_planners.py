"""Benchmark the planners on the paper's map size and draw the Figure 7 analog.

A 40 m x 40 m procedural terrain at 0.02 m (2000 x 2000 cells) goes through
``terrain_features`` and ``gep_cost`` (with its labels). Start-goal pairs 35 m apart
are drawn with a seeded generator between cells with at least 1 m of clearance, with
a random start heading, until ``--queries`` of them are solvable by hybrid A* (or
``--tries`` are spent); on each solvable pair, on one core:

* cold hybrid A* (empty caches: input checks, obstacle index, Dijkstra heuristic,
  search), replan to the same goal from the pose 1 m along the path (cached map and
  heuristic), expansions per second of the search, classical A*;
* path length, integrated terrain cost and expected traverse time (the speed model of
  ``marstta.planners.speed_model``): the Table 4 analog;
* peak extra memory of one cold hybrid query (in a subprocess);
* the JIT compile time, apart, in subprocesses with an empty and a warm numba cache.

Times are wall clock (the issue's targets) and, beside them, this thread's CPU time,
which other jobs on a shared machine inflate far less; the load average is printed
with each map, and the machine-speed probe of ``benchmd.speed_probe_ms`` at the start
and the end (on a shared virtual machine the same code's CPU time has changed by a
factor of two between hours).

Writes the "planners" section of docs/benchmarks.md, and for the map with the most
solvable queries the Table 4 analog into docs/planning.md and the picture
docs/img/planners_fig7.png.

    python scripts/bench_planners.py [--difficulty medium easy] [--seed 0] [--runs 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from benchmd import machine_line, speed_probe_ms, write_section  # noqa: E402
from scipy import ndimage  # noqa: E402

from marstta.envs import generate_terrain  # noqa: E402
from marstta.planners import (  # noqa: E402
    PlannerParams,
    clear_cache,
    plan,
    traverse_time,
)
from marstta.tta import gep_cost, terrain_features  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PLANNING_DOC = ROOT / "docs" / "planning.md"
FIGURE = ROOT / "docs" / "img" / "planners_fig7.png"
RES = 0.02
SIZE_M = 40.0
DIST_M = 35.0
CLEARANCE_M = 1.0
TARGETS = {"cold": 0.5, "replan": 0.05, "rate": 1e6, "memory_mb": 500.0, "astar": 0.3}
JIT_SNIPPET = (
    "import time; t0 = time.perf_counter(); import numpy as np; "
    "from marstta.planners import plan; c = np.zeros((200, 200), np.float32); "
    "plan(c, (1.0, 5.0, 0.0), (9.0, 5.0), resolution=0.05); "
    "plan(c, (1.0, 5.0, 0.0), (9.0, 5.0), resolution=0.05, planner='astar'); "
    "print(time.perf_counter() - t0)"
)


def cost_map(seed: int, difficulty: str) -> np.ndarray:
    terrain = generate_terrain(seed, size_m=SIZE_M, resolution=RES, difficulty=difficulty)
    return gep_cost(terrain_features(terrain.height, terrain.resolution), terrain.labels)


def clear_cells(cost: np.ndarray) -> np.ndarray:
    """World centres (N, 2) of the cells more than CLEARANCE_M from an impassable cell
    and from the map edge (the planners treat the edge as an obstacle)."""
    free = np.pad(cost < 1.0, 1, constant_values=False)
    clearance = ndimage.distance_transform_edt(free)[1:-1, 1:-1] * RES
    rows, cols = np.nonzero(clearance > CLEARANCE_M)
    return np.column_stack([(cols + 0.5) * RES, (rows + 0.5) * RES])


def draw_queries(cost: np.ndarray, seed: int, wanted: int, tries: int):
    """Seeded start-goal pairs DIST_M apart; returns (solvable queries, tries, no_path
    times). A query is (start (3,), goal (2,))."""
    xy = clear_cells(cost)
    rng = np.random.default_rng(seed)
    found, failed_times, n = [], [], 0
    while len(found) < wanted and n < tries:
        s = xy[rng.integers(len(xy))]
        d = np.hypot(*(xy - s).T)
        ring = np.nonzero(np.abs(d - DIST_M) < 0.5)[0]
        if ring.size == 0:
            continue
        g = xy[ring[rng.integers(ring.size)]]
        start = np.array([s[0], s[1], rng.uniform(-np.pi, np.pi)])
        n += 1
        r = plan(cost, start, g, resolution=RES)
        if r.ok:
            found.append((start, g))
        else:
            failed_times.append(r.time_s)
    return found, n, failed_times


def median_of(fn, runs: int):
    """(median wall time, median CPU time of this thread, median (wall, CPU) search time
    of the planner's ``info`` (nan where it reports none), last result) of ``runs``
    calls."""
    times, cpus, searches, last = [], [], [], None
    for _ in range(runs):
        c0 = time.thread_time()
        last = fn()
        cpus.append(time.thread_time() - c0)
        times.append(last.time_s)
        searches.append((last.info.get("search_s", np.nan),
                         last.info.get("search_cpu_s", np.nan)))
    search_s, search_cpu = np.median(searches, axis=0).tolist()
    return float(np.median(times)), float(np.median(cpus)), (search_s, search_cpu), last


def pose_along(poses: np.ndarray, s_m: float) -> np.ndarray:
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poses[:, :2], axis=0).T))])
    return poses[min(int(np.searchsorted(arc, s_m)), len(poses) - 1)]


def memory_probe(npy: str, start: list[float], goal: list[float]) -> None:
    """Subprocess mode: peak RSS growth of one cold hybrid query, printed as JSON."""
    cost = np.load(npy)
    c = np.zeros((200, 200), np.float32)
    plan(c, (1.0, 5.0, 0.0), (9.0, 5.0), resolution=0.05)  # load the JIT cache
    clear_cache()
    Path("/proc/self/clear_refs").write_text("5")  # reset the peak RSS (VmHWM)
    before = _status_kb("VmRSS")
    r = plan(cost, start, goal, resolution=RES)
    print(json.dumps({"status": r.status, "extra_mb": (_status_kb("VmHWM") - before) / 1024}))


def _status_kb(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise RuntimeError(f"no {field} in /proc/self/status")


def jit_times() -> tuple[float, float]:
    """(first-call time with an empty numba cache, with the warm cache), seconds."""
    env = dict(os.environ)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for cache in (tmp, None):
            if cache:
                env["NUMBA_CACHE_DIR"] = cache
            else:
                env.pop("NUMBA_CACHE_DIR", None)
            res = subprocess.run([sys.executable, "-c", JIT_SNIPPET], env=env, check=True,
                                 capture_output=True, text=True, cwd=ROOT)
            out.append(float(res.stdout.strip().splitlines()[-1]))
    return out[0], out[1]


def figure(cost: np.ndarray, pairs, path: Path) -> None:
    """Both planners' paths of every solvable query over the cost map (one panel each)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(pairs)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.4), squeeze=False)
    extent = (0, cost.shape[1] * RES, 0, cost.shape[0] * RES)
    for i, (ax, (hyb, ast)) in enumerate(zip(axes[0], pairs, strict=True), 1):
        im = ax.imshow(cost, origin="lower", cmap="RdYlGn_r", vmin=0, vmax=1, extent=extent)
        ax.plot(ast.poses[:, 0], ast.poses[:, 1], color="white", lw=1.5, label="classical A*")
        ax.plot(hyb.poses[:, 0], hyb.poses[:, 1], color="darkorange", lw=1.7,
                label="hybrid A* (TTA-GEP)")
        s, g = hyb.poses[0], hyb.poses[-1]
        ax.arrow(s[0], s[1], 1.5 * np.cos(s[2]), 1.5 * np.sin(s[2]), width=0.15, color="blue")
        ax.plot(*s[:2], "o", color="blue", ms=7)
        ax.plot(*g[:2], "s", color="magenta", ms=7)
        for label, p, colour in (("S", s, "blue"), ("D", g, "magenta")):
            ax.annotate(label, p[:2], xytext=(6, 6), textcoords="offset points", color=colour,
                        fontsize=13, weight="bold")
        ax.set_title(f"query {i}: A* {ast.length_m:.1f} m, hybrid {hyb.length_m:.1f} m")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="lower right", framealpha=0.85, fontsize=8)
    fig.colorbar(im, ax=axes[0].tolist(), label="C_GEP (1 = impassable)", shrink=0.8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--difficulty", nargs="+", default=["medium", "easy"])
    ap.add_argument("--seed", type=int, default=0, help="terrain seed")
    ap.add_argument("--query-seed", type=int, default=1)
    ap.add_argument("--queries", type=int, default=3)
    ap.add_argument("--tries", type=int, default=150)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--memory-probe", nargs=3, metavar=("NPY", "START", "GOAL"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_probe:
        npy, start, goal = args.memory_probe
        memory_probe(npy, json.loads(start), json.loads(goal))
        return

    machine = machine_line()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    probe_start = speed_probe_ms()
    jit_cold, jit_warm = jit_times()
    p = PlannerParams()
    cpus = sorted(os.sched_getaffinity(0))
    pinned = f", pinned to CPU {', '.join(map(str, cpus))}" if len(cpus) < os.cpu_count() else ""
    lines = [
        "## Planners (issue 7): hybrid A* and classical A* on TTA-GEP costs",
        "",
        f"Command: `python scripts/bench_planners.py --difficulty {' '.join(args.difficulty)} "
        f"--seed {args.seed} --query-seed {args.query_seed} --queries {args.queries} "
        f"--tries {args.tries} --runs {args.runs}`, started {started}. "
        f"Machine: {machine}. One core (`NUMBA_NUM_THREADS=1`{pinned}); medians of "
        f"{args.runs} runs; wall clock, and in brackets the thread's CPU time.",
        "",
        f"JIT compile (first plan with each planner, empty numba cache): {jit_cold:.1f} s; "
        f"with the warm on-disk cache: {jit_warm:.2f} s (both include importing). Not "
        "included in any time below.",
        "",
        f"Maps: `generate_terrain({args.seed}, size_m={SIZE_M}, resolution={RES}, "
        "difficulty=...)` -> `terrain_features` -> `gep_cost` with its labels: 2000 x 2000 "
        f"cells. Queries: start and goal {DIST_M:.0f} +- 0.5 m apart on cells with > "
        f"{CLEARANCE_M:.0f} m clearance from impassable cells and the map edge, random start "
        "heading, drawn with seed "
        f"{args.query_seed}, for the forward-only {p.rover.length_m} x {p.rover.width_m} m "
        f"rover with R_mr = {p.min_turn_radius_m} m (PlannerParams defaults).",
        "",
    ]
    best = None
    for difficulty in args.difficulty:
        section, table4, figure_paths = bench_map(difficulty, args)
        lines += section
        if table4 and (best is None or len(table4) > len(best[1])):
            best = (difficulty, table4, figure_paths)  # the map with most solvable queries
    lines += [
        "",
        f"Machine-speed probe (`benchmd.speed_probe_ms`, lower is faster): {probe_start:.0f} ms "
        f"at the start, {speed_probe_ms():.0f} ms at the end of this run.",
        "",
        "Cold = `clear_cache()` then `plan(cost_array, ...)`: input checks and map "
        "fingerprint, obstacle index, grid Dijkstra heuristic, search. Replan = the same "
        "goal from the pose 1 m along the first path, the map and heuristic cached (passing "
        "a `CostMap` instead of the array also skips the per-call input scan). Expansions/s "
        "= expansions / median search time of the cold runs (wall; CPU). Memory: growth of "
        "the peak RSS of a fresh process during one cold query (cost copy, obstacle index, "
        "heuristic, search).",
    ]
    write_section("planners", "\n".join(lines))
    print("\n".join(lines))
    if best is not None:
        difficulty, table4, (cost, pairs) = best
        figure(cost, pairs, FIGURE)
        write_table4(table4, args, difficulty)


def bench_map(difficulty: str, args):
    """Timing rows of one map; returns (markdown lines, Table 4 rows, figure inputs)."""
    t0 = time.perf_counter()
    cost = cost_map(args.seed, difficulty)
    map_s = time.perf_counter() - t0
    impassable = float((cost >= 1).mean())
    queries, tried, failed = draw_queries(cost, args.query_seed, args.queries, args.tries)
    print(f"{difficulty}: {len(queries)} solvable of {tried} drawn queries")
    lines = [
        f"### difficulty=\"{difficulty}\"",
        "",
        f"{impassable:.1%} of the cells impassable (map built in {map_s:.1f} s, not timed "
        f"below). **{len(queries)} of {tried} drawn queries are solvable** by hybrid A*; the "
        "others were answered \"no_path\" in median "
        f"{np.median(failed) * 1e3 if failed else float('nan'):.0f} ms (max "
        f"{max(failed) * 1e3 if failed else float('nan'):.0f} ms), cold, heuristic included.",
        "",
    ]
    rows, table4, fig = [], [], None
    load_start = os.getloadavg()[0]
    for start, goal in queries:
        def cold(start=start, goal=goal):
            clear_cache()
            return plan(cost, start, goal, resolution=RES)

        cold_s, cold_cpu, (search_s, search_cpu), hyb = median_of(cold, args.runs)
        rate, rate_cpu = hyb.expansions / search_s, hyb.expansions / search_cpu
        pose = pose_along(hyb.poses, 1.0)
        plan(cost, start, goal, resolution=RES)  # map and heuristic cached
        replan_s, replan_cpu, _, rep = median_of(
            lambda pose=pose, goal=goal: plan(cost, pose, goal, resolution=RES), args.runs)
        astar_s, astar_cpu, _, ast = median_of(lambda start=start, goal=goal: plan(
            cost, start, goal, resolution=RES, planner="astar"), args.runs)
        with tempfile.TemporaryDirectory() as tmp:
            npy = os.path.join(tmp, "cost.npy")
            np.save(npy, cost)
            out = subprocess.run(
                [sys.executable, __file__, "--memory-probe", npy, json.dumps(start.tolist()),
                 json.dumps(goal.tolist())], check=True, capture_output=True, text=True)
            mem_mb = json.loads(out.stdout.strip().splitlines()[-1])["extra_mb"]
        rows.append(dict(start=start, goal=goal, cold=cold_s, cold_cpu=cold_cpu, hyb=hyb,
                         rate=rate, rate_cpu=rate_cpu, replan=replan_s, replan_cpu=replan_cpu,
                         replan_exp=rep.expansions, replan_status=rep.status, astar=astar_s,
                         astar_cpu=astar_cpu, ast=ast, mem=mem_mb))
        table4.append((ast, hyb, traverse_time(ast.poses, cost, RES),
                       traverse_time(hyb.poses, cost, RES)))
        fig = (cost, (fig[1] if fig else []) + [(hyb, ast)])
        print(f"query {len(rows)}: cold {cold_s * 1e3:.0f} ({cold_cpu * 1e3:.0f}) ms "
              f"({hyb.expansions} exp, {rate / 1e6:.2f} ({rate_cpu / 1e6:.2f}) M/s), replan "
              f"{replan_s * 1e3:.1f} ({replan_cpu * 1e3:.1f}) ms, A* {astar_s * 1e3:.0f} "
              f"({astar_cpu * 1e3:.0f}) ms, memory +{mem_mb:.0f} MB, load "
              f"{os.getloadavg()[0]:.2f}")
    if not rows:
        # still time classical A* (a point robot) on the first drawn queries
        rng = np.random.default_rng(args.query_seed)
        xy = clear_cells(cost)
        lines += ["| query (start -> goal) | classical A* (ms) | A* expansions | A* status |",
                  "|---|---|---|---|"]
        done = 0
        while done < args.queries:
            s = xy[rng.integers(len(xy))]
            ring = np.nonzero(np.abs(np.hypot(*(xy - s).T) - DIST_M) < 0.5)[0]
            if ring.size == 0:
                continue
            g = xy[ring[rng.integers(ring.size)]]
            start = np.array([s[0], s[1], rng.uniform(-np.pi, np.pi)])
            astar_s, astar_cpu, _, ast = median_of(lambda start=start, g=g: plan(
                cost, start, g, resolution=RES, planner="astar"), args.runs)
            lines.append(f"| ({s[0]:.2f}, {s[1]:.2f}) -> ({g[0]:.2f}, {g[1]:.2f}) | "
                         f"{astar_s * 1e3:.0f} ({astar_cpu * 1e3:.0f}) | {ast.expansions} | "
                         f"{ast.status} |")
            done += 1
        return lines + ["", f"Load average {load_start:.2f} when the timings began, "
                        f"{os.getloadavg()[0]:.2f} at their end.", ""], table4, fig
    lines += [
        "| query (start x, y, yaw -> goal x, y) | cold hybrid A* (ms) | of which heuristic "
        "(ms) | expansions | expansions/s | replan same goal (ms) | replan expansions (status) | "
        "classical A* (ms) | A* expansions | extra memory (MB) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        s, g = r["start"], r["goal"]
        lines.append(
            f"| ({s[0]:.2f}, {s[1]:.2f}, {s[2]:.2f}) -> ({g[0]:.2f}, {g[1]:.2f}) | "
            f"{r['cold'] * 1e3:.0f} ({r['cold_cpu'] * 1e3:.0f}) | "
            f"{r['hyb'].info['heuristic_s'] * 1e3:.0f} | {r['hyb'].expansions} | "
            f"{r['rate'] / 1e6:.2f} M ({r['rate_cpu'] / 1e6:.2f} M) | "
            f"{r['replan'] * 1e3:.1f} ({r['replan_cpu'] * 1e3:.1f}) | {r['replan_exp']} "
            f"({r['replan_status']}) | "
            f"{r['astar'] * 1e3:.0f} ({r['astar_cpu'] * 1e3:.0f}) | {r['ast'].expansions} | "
            f"{r['mem']:.0f} |")
    yes = {True: "met", False: "**missed**"}

    def verdict(key: str, cpu: bool) -> str:
        name = key + ("_cpu" if cpu else "")
        if key == "rate":
            return yes[min(r[name] for r in rows) >= TARGETS[key]]
        # a replan that found no path proves nothing about replanning speed
        judged = [r for r in rows if key != "replan" or r["replan_status"] == "ok"]
        if not judged:
            return "not measured (no replan found a path)"
        return yes[max(r[name] for r in judged) <= TARGETS[key]]

    def targets(cpu: bool) -> str:
        return (f"cold hybrid <= 0.5 s {verdict('cold', cpu)}; replan <= 50 ms "
                f"{verdict('replan', cpu)}; >= 1 M expansions/s {verdict('rate', cpu)}; "
                f"classical A* <= 0.3 s {verdict('astar', cpu)}")

    mem = yes[max(r["mem"] for r in rows) <= TARGETS["memory_mb"]]
    lines += [
        "",
        f"Load average {load_start:.2f} when the timings began, {os.getloadavg()[0]:.2f} at "
        "their end.",
        "",
        f"Targets (worst query), wall clock: {targets(False)}; memory <= 500 MB {mem}. "
        f"On CPU time: {targets(True)}.",
        "",
    ]
    return lines, table4, fig


def write_table4(table4, args, difficulty: str) -> None:
    lines = [
        "| query | method | expected time (s) | length (m) | integrated cost (m) | "
        "planning time (ms) |",
        "|---|---|---|---|---|---|",
    ]
    for i, (ast, hyb, t_a, t_h) in enumerate(table4, 1):
        lines += [
            f"| {i} | classical A* | {t_a:.1f} | {ast.length_m:.2f} | {ast.cost:.2f} | "
            f"{ast.time_s * 1e3:.0f} |",
            f"| {i} | hybrid A* (ours) | {t_h:.1f} | {hyb.length_m:.2f} | {hyb.cost:.2f} | "
            f"{hyb.time_s * 1e3:.0f} |",
            f"| {i} | change (%) | {100 * (t_h / t_a - 1):+.2f} | "
            f"{100 * (hyb.length_m / ast.length_m - 1):+.2f} | "
            f"{100 * (hyb.cost / ast.cost - 1):+.2f} | |",
        ]
    note = (f"Generated by `python scripts/bench_planners.py` (terrain seed {args.seed}, "
            f"difficulty \"{difficulty}\", query seed {args.query_seed}); planning time of "
            "the last (warm) run.")
    write_section("table4", note + "\n\n" + "\n".join(lines), doc=PLANNING_DOC)


if __name__ == "__main__":
    main()
