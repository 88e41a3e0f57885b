"""Aggregate episode records per agent: success rate, SPL, means with 95% intervals.

SPL is success weighted by path length (Anderson et al. 2018, "On Evaluation of
Embodied Navigation Agents"): ``mean(S_i * l_i / max(p_i, l_i))`` with ``l_i`` the
reference (shortest feasible) path length of the task and ``p_i`` the distance driven.
Success rates carry Wilson score intervals; means carry Student-t intervals, clipped at
zero (every averaged quantity is a count, a length, a time or a ratio).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np
from scipy import stats as sps

#: The follower's cross-track error of an episode (m; None for agents without a path).
CROSS_TRACK_FIELDS = ("cross_track_p50_m", "cross_track_p90_m", "cross_track_max_m")
#: Ways an episode ends, in display order: the episode's ``outcome``
#: (:func:`marstta.bench.episode.rollout`), or the runner's ``status`` when the episode
#: could not finish (``error``, ``worker_died``). Every record counts under exactly one.
OUTCOMES = ("success", "entrapped", "rolled_over", "no_path", "timeout", "left_map",
            "sim_unstable", "error", "worker_died")


def outcome_of(record: dict[str, Any]) -> str:
    """The outcome a record counts under; ``ValueError`` for one outside
    :data:`OUTCOMES`, so that no episode drops out of a table."""
    outcome = record.get("outcome") if record.get("status", "ok") == "ok" else None
    outcome = outcome if outcome is not None else record.get("status")
    if outcome not in OUTCOMES:
        raise ValueError(f"episode {record.get('key', '?')} ended as {outcome!r}, not one of "
                         f"{OUTCOMES}")
    return outcome

#: Per-episode numbers averaged per agent: (record field, label).
MEANS = (
    ("collisions", "collisions"),
    ("time_to_goal_s", "time to goal (s, successes)"),
    ("path_length_m", "path length (m)"),
    ("mean_slip", "mean slip"),
    ("mean_sinkage_m", "mean sinkage (m)"),
    ("planning_time_s", "planning time (s)"),
    ("wall_time_s", "wall time (s)"),
)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion."""
    if n == 0:
        return (math.nan, math.nan)
    z = float(sps.norm.ppf(0.5 + confidence / 2.0))
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def mean_interval(values: list[float], confidence: float = 0.95,
                  lower_bound: float = -math.inf) -> tuple[float, float, float]:
    """(mean, low, high) with a Student-t interval, ``low`` clipped at ``lower_bound`` (a
    count or a length cannot be negative); NaN for no values, no width for one."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return (math.nan, math.nan, math.nan)
    m = float(v.mean())
    if v.size == 1:
        return (m, m, m)
    half = float(sps.t.ppf(0.5 + confidence / 2.0, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return (m, max(lower_bound, m - half), m + half)


def spl(records: list[dict[str, Any]]) -> float:
    """Success weighted by path length over ``records`` (NaN if empty)."""
    if not records:
        return math.nan
    terms = []
    for r in records:
        ref, driven = r.get("reference_length_m"), r.get("path_length_m")
        if r.get("success") and ref and driven is not None:
            terms.append(ref / max(driven, ref))
        else:
            terms.append(0.0)
    return float(np.mean(terms))


def family_of(record: dict[str, Any]) -> str:
    """The task family of an episode record: its env's ``task_family`` (the record's
    ``env_config``, else its spec's ``env`` override; ``any`` when neither says)."""
    config = record.get("env_config") or record.get("spec", {}).get("env", {})
    return config.get("task_family", "any")


def aggregate(records: list[dict[str, Any]], by_family: bool = False) -> list[dict[str, Any]]:
    """One row per agent (in first-seen order), or per agent and task family
    (:func:`family_of`, then a ``family`` field) with ``by_family``, with counts, rates,
    SPL and mean intervals."""
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        key = (r["spec"]["agent"], family_of(r)) if by_family else (r["spec"]["agent"],)
        groups[key].append(r)
    rows = []
    for key, recs in groups.items():
        n = len(recs)
        wins = sum(bool(r.get("success")) for r in recs)
        lo, hi = wilson_interval(wins, n)
        row: dict[str, Any] = {"agent": key[0], "episodes": n, "success_rate": wins / n,
                               "success_low": lo, "success_high": hi, "spl": spl(recs)}
        if by_family:
            row["family"] = key[1]
        ends = [outcome_of(r) for r in recs]
        for outcome in OUTCOMES:
            row[f"n_{outcome}"] = ends.count(outcome)
        for key, _ in MEANS:
            vals = [r.get(key) for r in recs
                    if key != "time_to_goal_s" or r.get("success")]
            row[key], row[f"{key}_low"], row[f"{key}_high"] = mean_interval(vals, lower_bound=0.0)
        rows.append(row)
    return rows


#: Results of a replan record entry that was a plan: ``marstta.nav.navigator.PLAN_RESULTS``
#: (not imported: the navigator loads the simulator; a test keeps the two equal).
PLAN_RESULTS = ("new", "kept", "failed")


def _count(keys) -> dict[str, int]:
    counts: dict[str, int] = defaultdict(int)
    for k in keys:
        counts[k] += 1
    return counts


def _median_and_max(values: list[float | None]) -> tuple[float, float] | None:
    """(median, max) of the values that are not None; None when none is."""
    known = [v for v in values if v is not None]
    return (float(np.median(known)), float(np.max(known))) if known else None


def replan_summary(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per agent with a replan record (``replan_events``, :mod:`marstta.nav.navigator`):
    episodes, plans per episode, the share of plans by reason and by answering mode,
    plans kept, failed plans, occupied starts, back-outs by recovery behaviour (the
    ``mode`` of a ``backout`` entry), the mean cusps of adopted plans, and the median and
    largest of the episodes' p90 cross-track error (m; None without tracking)."""
    by_agent: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        if r.get("replan_events"):
            by_agent[r["spec"]["agent"]].append(r)
    rows = []
    for agent, recs in by_agent.items():
        events = [e for r in recs for e in r["replan_events"]]
        plans = [e for e in events if e["result"] in PLAN_RESULTS]
        adopted = [e for e in plans if e["result"] == "new"]
        reasons: dict[str, int] = defaultdict(int)
        for e in plans:
            reasons[e["reason"]] += 1
        modes: dict[str, int] = defaultdict(int)
        for e in adopted:
            modes[e["mode"]] += 1
        rows.append({
            "agent": agent, "episodes": len(recs),
            "plans_per_episode": len(plans) / len(recs),
            "reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
            "modes": dict(sorted(modes.items(), key=lambda kv: -kv[1])),
            "kept": sum(e["result"] == "kept" for e in plans),
            "failed": sum(e["result"] == "failed" for e in plans),
            "backouts": sum(e["result"] == "backout" for e in events),
            "recoveries": dict(sorted(_count(e["mode"] or "backout" for e in events
                                             if e["result"] == "backout").items())),
            "start_occupied": sum(e["result"] == "start_occupied" for e in events),
            "mean_cusps": float(np.mean([e["cusps"] for e in adopted])) if adopted else 0.0,
            "cross_track_p90_m": _median_and_max([r.get("cross_track_p90_m") for r in recs]),
        })
    return rows
