"""The computed text of docs/results.md: targets, headline sentences, tables of outcomes,
replan reasons and the Table 4 analog, from benchmark records (``scripts/results_report.py``
assembles them). Every number in a sentence here is counted from the records given.
"""

from __future__ import annotations

import numpy as np

from .report import code_line
from .stats import (
    CROSS_TRACK_FIELDS,
    PLAN_RESULTS,
    aggregate,
    family_of,
    outcome_of,
    replan_summary,
    spl,
    wilson_interval,
)

GEOMETRY_ONLY = ("hybrid_geom", "astar_geom")
#: The benchmark's targets (issue 28): (what, agent or agents, perception, task family or
#: None for all, measure, comparison, bound).
TARGETS = (
    ("hybrid_gep success, Navcam + learned classifier", ("hybrid_gep",), "navcam", None,
     "success", ">=", 0.90),
    ("hybrid_gep success, ground truth", ("hybrid_gep",), "truth", None, "success", ">=",
     0.95),
    ("hybrid_gep entrapped or rolled over, Navcam", ("hybrid_gep",), "navcam", None,
     "entrapped_or_rolled_over", "<=", 0.0),
    ("hybrid_gep entrapped or rolled over, ground truth", ("hybrid_gep",), "truth", None,
     "entrapped_or_rolled_over", "<=", 0.0),
    ("hybrid_gep no path, Navcam", ("hybrid_gep",), "navcam", None, "no_path", "<=", 0.05),
    ("hybrid_gep no path, ground truth", ("hybrid_gep",), "truth", None, "no_path", "<=",
     0.05),
    ("hybrid_gep SPL, Navcam + learned classifier", ("hybrid_gep",), "navcam", None, "spl",
     ">=", 0.60),
    ("hybrid_gep cross-track p90 (m; median of the episodes' p90), Navcam",
     ("hybrid_gep",), "navcam", None, "cross_track_p90_m", "<=", 0.25),
    ("hybrid_gep cross-track p90 (m; median of the episodes' p90), ground truth",
     ("hybrid_gep",), "truth", None, "cross_track_p90_m", "<=", 0.25),
    ("straight-to-goal success (the tasks need a planner)", ("straight",), "truth", None,
     "success", "<=", 0.50),
    ("straight-to-goal success on `hazard` (near 0)", ("straight",), "truth", "hazard",
     "success", "<=", 0.05),
    ("geometry-only planners entrapped (the tasks need the classes)", GEOMETRY_ONLY,
     "truth", None, "entrapped", ">=", 0.25),
)
#: A Navcam episode of a task this long (start to goal, m) should take at most this wall
#: time (s) on one core.
NAVCAM_EPISODE_M = (20.0, 30.0)
NAVCAM_EPISODE_WALL_S = 120.0


def of(records: list[dict], *agents: str) -> list[dict]:
    return [r for r in records if r["spec"]["agent"] in agents]


def task_of(record: dict) -> tuple[str, int]:
    """The task of an episode: (difficulty, seed)."""
    return record["spec"]["difficulty"], record["spec"]["seed"]


def share(records: list[dict], outcome: str) -> tuple[int, int]:
    """(episodes ending ``outcome``, episodes)."""
    return sum(outcome_of(r) == outcome for r in records), len(records)


def rate_text(records: list[dict], outcome: str) -> str:
    """'k of n (p %, 95 % CI [lo, hi])'."""
    k, n = share(records, outcome)
    if not n:
        return "no episodes"
    lo, hi = wilson_interval(k, n)
    return f"{k} of {n} ({100 * k / n:.0f} %, 95 % CI [{100 * lo:.0f}, {100 * hi:.0f}])"


def scope(records: list[dict]) -> str:
    """Which suite, difficulties and seeds ``records`` cover, and the code behind them."""
    suites = sorted({r["spec"].get("suite") or "" for r in records})
    named = ", ".join(s for s in suites if s)
    where = (f"Suite {named}" if named else "No suite") + (
        " and tasks of no suite" if named and "" in suites else "")
    parts = []
    for difficulty in sorted({r["spec"]["difficulty"] for r in records}):
        seeds = sorted({r["spec"]["seed"] for r in records
                        if r["spec"]["difficulty"] == difficulty})
        parts.append(f"`{difficulty}` seeds {seeds[0]}-{seeds[-1]} ({len(seeds)})")
    agents = sorted({r["spec"]["agent"] for r in records})
    return (f"{where}: {'; '.join(parts)}; {len(records)} episodes of "
            f"{len(agents)} agents. {code_line(records)}")


def per_difficulty(records: list[dict]) -> str:
    """Success and entrapments per agent and difficulty (per task family and difficulty
    when the records hold several families)."""
    families = sorted({family_of(r) for r in records})

    def column(r: dict) -> str:
        d = r["spec"]["difficulty"]
        return f"{family_of(r)} {d}" if len(families) > 1 else d

    difficulties = sorted({column(r) for r in records})
    head = "| agent | " + " | ".join(f"{d}: success | {d}: entrapped" for d in difficulties)
    lines = [head + " |", "|---|" + "---|---|" * len(difficulties)]
    for row in aggregate(records):
        cells = []
        for d in difficulties:
            mine = [r for r in of(records, row["agent"]) if column(r) == d]
            k, n = share(mine, "success")
            e, _ = share(mine, "entrapped")
            cells += [f"{k}/{n}", str(e)]
        lines.append(f"| {row['agent']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def headline(records: list[dict], label: str) -> str:
    """The computed sentences of a headline: ``label`` names the map (e.g. "With the
    Navcam map and the learned classifier")."""
    gep, straight = of(records, "hybrid_gep"), of(records, "straight")
    geom = of(records, *GEOMETRY_ONLY)
    text = [f"{label}, the paper's planner (`hybrid_gep`) reached the goal in "
            f"{rate_text(gep, 'success')}"]
    if straight:
        text.append(f"straight-to-goal in {rate_text(straight, 'success')}")
    sentence = ", ".join(text) + "."
    if geom:
        sentence += (f" Geometry-only planners were entrapped in "
                     f"{rate_text(geom, 'entrapped')}, `hybrid_gep` in "
                     f"{rate_text(gep, 'entrapped')}.")
    return sentence


def measure(records: list[dict], measure_name: str) -> tuple[float, str]:
    """(value, how it was counted) of a target's measure: a share of outcomes
    (``entrapped_or_rolled_over`` adds two), ``spl``, or the median over the episodes
    of a per-episode number (``cross_track_p90_m``)."""
    if not records:
        return float("nan"), "not run"
    if measure_name == "spl":
        return spl(records), f"{len(records)} episodes"
    if measure_name in CROSS_TRACK_FIELDS:
        known = [r[measure_name] for r in records if r.get(measure_name) is not None]
        if not known:
            return float("nan"), "not recorded"
        return float(np.median(known)), f"{len(known)} episodes"
    if measure_name == "entrapped_or_rolled_over":
        k = sum(share(records, o)[0] for o in ("entrapped", "rolled_over"))
        return k / len(records), f"{k} of {len(records)}"
    k, n = share(records, measure_name)
    return k / n, f"{k} of {n}"


def targets_table(navcam: list[dict], truth: list[dict]) -> str:
    """Each target with what was measured and whether it is met."""
    runs = {"navcam": navcam, "truth": truth}
    lines = ["| target | bound | measured | met |", "|---|---|---|---|"]
    for what, agents, run, family, name, op, bound in TARGETS:
        records = [r for r in of(runs[run], *agents) if family in (None, family_of(r))]
        value, counted = measure(records, name)
        met = "n/a" if not np.isfinite(value) else (
            "yes" if (value >= bound if op == ">=" else value <= bound) else "no")
        shown = f"{value:.2f} ({counted})" if np.isfinite(value) else counted
        lines.append(f"| {what} | {op} {bound:.2f} | {shown} | {met} |")
    lo, hi = NAVCAM_EPISODE_M
    walls = [r["wall_time_s"] for r in of(navcam, "hybrid_gep")
             if outcome_of(r) not in ("error", "worker_died") and lo <= r["straight_line_m"] <= hi]
    what = f"wall time of a {lo:.0f}-{hi:.0f} m Navcam episode (`hybrid_gep`"
    bound = f"<= {NAVCAM_EPISODE_WALL_S:.0f} s"
    if walls:
        median = float(np.median(walls))
        lines.append(f"| {what}, median of {len(walls)}) | {bound} | {median:.0f} s | "
                     f"{'yes' if median <= NAVCAM_EPISODE_WALL_S else 'no'} |")
    else:
        lines.append(f"| {what}) | {bound} | no such episode | n/a |")
    return "\n".join(lines)


def perception_cost(navcam: list[dict], truth: list[dict]) -> str:
    """Success with the Navcam map against the ground truth, on the same tasks."""
    lines = ["| agent | tasks | success, Navcam | success, ground truth | entrapped, Navcam "
             "| entrapped, ground truth |", "|---|---|---|---|---|---|"]
    for agent in sorted({r["spec"]["agent"] for r in navcam}):
        both = ({task_of(r) for r in of(navcam, agent)}
                & {task_of(r) for r in of(truth, agent)})
        if not both:
            continue
        nav = [r for r in of(navcam, agent) if task_of(r) in both]
        same = [r for r in of(truth, agent) if task_of(r) in both]
        lines.append(f"| {agent} | {len(nav)} | {share(nav, 'success')[0]} | "
                     f"{share(same, 'success')[0]} | {share(nav, 'entrapped')[0]} | "
                     f"{share(same, 'entrapped')[0]} |")
    return "\n".join(lines)


def failure_table(records: list[dict], agents: tuple[str, ...] = ("hybrid_gep", "astar_gep")
                  ) -> str:
    """One row per episode of ``agents`` that did not reach the goal: its task, outcome,
    how far it drove and ended from the goal, and the last entry of its replan record
    (why it planned, what came of it, the planner's message)."""
    lines = ["| agent | task | outcome | driven (m) | left to the goal (m) | plans | last replan "
             "(reason, result, mode: message) |", "|---|---|---|---|---|---|---|"]
    failed = sorted((r for r in of(records, *agents) if outcome_of(r) != "success"),
                    key=lambda r: (r["spec"]["agent"], task_of(r)))
    for r in failed:
        events = r.get("replan_events") or []
        last = events[-1] if events else None
        said = ("none" if last is None else
                f"{last['reason']}, {last['result']}, {last['mode'] or 'no mode'}"
                + (f": {last['message']}" if last["message"] else ""))
        difficulty, seed = task_of(r)
        if outcome_of(r) in ("error", "worker_died"):  # no episode to speak of: its error
            said = r.get("error", "the worker died")
        lines.append(f"| {r['spec']['agent']} | {difficulty} {seed} | {outcome_of(r)} | "
                     f"{r.get('path_length_m', 0.0):.1f} | "
                     f"{r.get('final_distance_m', float('nan')):.1f} | "
                     f"{sum(e['result'] in PLAN_RESULTS for e in events)} | "
                     f"{said} |")
    if not failed:
        return f"Every episode of {', '.join(agents)} reached the goal."
    return "\n".join(lines)


def replan_table(records: list[dict]) -> str:
    """Why the navigators planned, which mode answered, what recovery did, how closely
    the rover followed."""
    lines = ["| agent | episodes | plans per episode | reasons (share of plans) | answered by "
             "(share of adopted plans) | kept | failed | occupied starts | back-outs "
             "(by behaviour) | cusps per adopted plan | cross-track p90, median / worst "
             "episode (m) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in replan_summary(records):
        n_plans = sum(row["reasons"].values()) or 1
        n_new = sum(row["modes"].values()) or 1
        reasons = ", ".join(f"{k} {100 * v / n_plans:.0f} %" for k, v in row["reasons"].items())
        modes = ", ".join(f"{k} {100 * v / n_new:.0f} %" for k, v in row["modes"].items())
        recoveries = ", ".join(f"{k} {v}" for k, v in row["recoveries"].items())
        xt = row["cross_track_p90_m"]
        tracking = "n/a" if xt is None else f"{xt[0]:.2f} / {xt[1]:.2f}"
        lines.append(f"| {row['agent']} | {row['episodes']} | {row['plans_per_episode']:.1f} "
                     f"| {reasons} | {modes} | {row['kept']} | {row['failed']} | "
                     f"{row['start_occupied']} | {row['backouts']}"
                     f"{f' ({recoveries})' if recoveries else ''} | {row['mean_cusps']:.1f} "
                     f"| {tracking} |")
    return "\n".join(lines)


def forward_only(truth: list[dict]) -> str:
    """The paper's forward-only planner against the practical one, on the same tasks."""
    fwd, practical = of(truth, "hybrid_gep_fwd"), of(truth, "hybrid_gep")
    if not fwd:
        return "(not run)"
    stuck = [r for r in fwd if outcome_of(r) == "no_path" and r["path_length_m"] < 0.5]
    return (f"The forward-only planner of the paper (`hybrid_gep_fwd`: no reverse legs, no "
            f"back-out) reached the goal in {rate_text(fwd, 'success')}; with reverse legs "
            f"and bounded recovery (`hybrid_gep`) {rate_text(practical, 'success')}. In "
            f"{len(stuck)} of its {len(fwd)} tasks the forward-only rover found no plan "
            f"before it had driven half a metre: the start, clear of impassable cells for "
            f"the rover's footprint, is boxed in for a 5 m turning radius.")


def table4(truth: list[dict], limit: int) -> str:
    """The offline Table 4 analog recomputed on closed-loop tasks that both A* GEP and
    hybrid A* GEP completed: expected time by the speed model, with and without the
    point turns it charges A*'s corners, against the simulated time to the goal."""
    import gymnasium as gym

    from marstta.nav.agents import make_agent
    from marstta.planners.metrics import path_length
    from marstta.planners.speed_model import SpeedModel, traverse_time

    by = {(r["spec"]["agent"], *task_of(r)): r for r in truth}
    both = sorted({(d, s) for a, d, s in by if a == "hybrid_gep"
                   and by[(a, d, s)].get("success")
                   and by.get(("astar_gep", d, s), {}).get("success")})
    if not both:
        return "No task was completed by both A* GEP and hybrid A* GEP.\n"
    both = both[:limit]
    model, no_turns = SpeedModel(), SpeedModel(point_turn_rate_rad_s=1e9)
    keys = ("a", "h", "a_nt", "h_nt", "a_len", "h_len", "a_sim", "h_sim", "a_drv", "h_drv")
    rows: dict[str, list[float]] = {k: [] for k in keys}
    for difficulty, seed in both:
        env_cfg = by[("hybrid_gep", difficulty, seed)]["spec"]["env"]
        env = gym.make("MarsTTA-v0", difficulty=difficulty, **env_cfg)
        try:
            obs, info = env.reset(seed=seed)
            grid = env.unwrapped.ground_truth.grid
            for agent, key in (("astar_gep", "a"), ("hybrid_gep", "h")):
                nav = make_agent(agent)
                nav.reset(env, obs, info)
                for suffix, speeds in (("", model), ("_nt", no_turns)):
                    rows[key + suffix].append(traverse_time(
                        nav.path, grid["cost"], grid.resolution, grid.origin, speeds))
                rows[f"{key}_len"].append(path_length(nav.path))
                rows[f"{key}_sim"].append(by[(agent, difficulty, seed)]["time_to_goal_s"])
                rows[f"{key}_drv"].append(by[(agent, difficulty, seed)]["path_length_m"])
        finally:
            env.close()
    mean = {k: float(np.mean(v)) for k, v in rows.items()}

    def change(a: str, h: str) -> float:
        return 100.0 * (mean[h] - mean[a]) / mean[a]

    def word(c: float) -> str:
        return f"{abs(c):.0f} % {'quicker' if c < 0 else 'slower'}"

    offline, flat, closed = change("a", "h"), change("a_nt", "h_nt"), change("a_sim", "h_sim")
    turn_share = 100.0 * (mean["a"] - mean["a_nt"]) / mean["a"]
    table = "\n".join([
        "| | A* GEP | hybrid A* GEP | change (%) |", "|---|---|---|---|",
        *(f"| {label} | {mean[a]:.{d}f} | {mean[h]:.{d}f} | {change(a, h):+.1f} |"
          for label, a, h, d in (
              ("offline: expected time of the first plan, speed model (s)", "a", "h", 0),
              ("offline: the same without point turns (s)", "a_nt", "h_nt", 0),
              ("offline: length of the first plan (m)", "a_len", "h_len", 1),
              ("closed loop: simulated time to the goal (s)", "a_sim", "h_sim", 0),
              ("closed loop: length driven (m)", "a_drv", "h_drv", 1)))])
    paper = ("as in the paper's Table 4" if offline < 0 else
             "unlike the paper's Table 4, where hybrid A* is quicker")
    return (f"Means over {len(both)} tasks both agents completed on the ground truth "
            f"({', '.join(f'{d} {s}' for d, s in both)}): each agent's first plan from the "
            f"start, timed by the speed model of `docs/planning.md` (top speed "
            f"{model.max_speed_m_s} m/s, a Mars rover's pace; the simulated rover drives at "
            f"up to {env.unwrapped.rover.max_speed_mps} m/s, so compare changes, not "
            f"seconds), against the closed loop.\n\n{table}\n\n"
            f"Offline, hybrid A* is {word(offline)} to drive than A*, {paper}. Point turns, "
            f"which the speed model charges each corner of an A* path sharper than the "
            f"turning circle, make up {turn_share:.0f} % of A*'s expected time; without "
            f"them hybrid A* is {word(flat)}. In closed loop it is {word(closed)}. The "
            f"simulated rover never turns on the spot: it steers within its turning radius "
            f"and pure pursuit rounds A*'s corners, so the point-turn time of the offline "
            f"column is never spent, and what remains is the length of each path and how "
            f"fast the rover can drive it.\n")


#: The RL baseline's targets (issue 20): success at least straight-to-goal's plus this,
#: entrapments at most this share of straight-to-goal's.
RL_SUCCESS_MARGIN = 0.25
RL_ENTRAPMENT_SHARE = 0.5


def rl_targets(records: list[dict], policy: str = "ppo", baseline: str = "straight") -> str:
    """The RL targets on ``records`` (the same tasks for every agent): ``policy``'s
    success against ``baseline``'s plus :data:`RL_SUCCESS_MARGIN`, and its entrapments
    against :data:`RL_ENTRAPMENT_SHARE` of the baseline's."""
    mine, base = of(records, policy), of(records, baseline)
    if not mine or not base:
        return f"(no {policy} or {baseline} episodes)"
    k, n = share(mine, "success")
    kb, nb = share(base, "success")
    e, _ = share(mine, "entrapped")
    eb, _ = share(base, "entrapped")
    bound = kb / nb + RL_SUCCESS_MARGIN
    lines = ["| target | bound | measured | met |", "|---|---|---|---|",
             f"| {policy} success | >= {baseline}'s {kb}/{nb} + {RL_SUCCESS_MARGIN:.2f} = "
             f"{bound:.2f} | {k / n:.2f} ({k}/{n}) | {'yes' if k / n >= bound else 'no'} |",
             f"| {policy} entrapments | <= {RL_ENTRAPMENT_SHARE:.2f} x {baseline}'s {eb} = "
             f"{RL_ENTRAPMENT_SHARE * eb:.1f} | {e} | "
             f"{'yes' if e <= RL_ENTRAPMENT_SHARE * eb else 'no'} |"]
    return "\n".join(lines)
