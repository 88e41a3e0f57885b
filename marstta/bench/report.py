"""Benchmark outputs: a CSV of every episode and a Markdown table per agent."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from .stats import CROSS_TRACK_FIELDS, MEANS, OUTCOMES, aggregate, family_of

#: Episode fields written to the CSV, in order (lists and dicts are left out).
CSV_FIELDS = ("key", "agent", "seed", "difficulty", "family", "perception", "status", "outcome",
              "success", "collisions", "rolled_over", "entrapped", "time_to_goal_s",
              "sim_time_s", "path_length_m", "reference_length_m", "straight_line_m",
              "final_distance_m", "mean_slip", "mean_sinkage_m", "max_sinkage_m",
              "curvature_tracking", *CROSS_TRACK_FIELDS, "planning_time_s", "replans", "steps",
              "wall_time_s", "error", "version", "commit", "changes", "config_hash")


def write_csv(records: list[dict[str, Any]], path: Path) -> Path:
    """One row per episode."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in records:
            spec = r.get("spec", {})
            w.writerow({**{k: spec.get(k) for k in ("agent", "seed", "difficulty", "perception")},
                        "family": family_of(r) if spec else None,
                        **{k: v for k, v in r.items() if not isinstance(v, list | dict)},
                        **r.get("code", {})})
    return path


def interval_text(mean: float, low: float, high: float, digits: int = 2) -> str:
    """A table cell: "mean [low, high]", the mean alone without an interval, "n/a"
    without a mean."""
    if not math.isfinite(mean):
        return "n/a"
    if not math.isfinite(low) or low == high:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """Per-agent table (per agent and family for rows of ``aggregate(by_family=True)``):
    success rate, SPL, failure causes and means with 95% intervals."""
    family = bool(rows) and "family" in rows[0]
    head = ["agent"] + (["family"] if family else []) + [
        "episodes", "success [95% CI]", "SPL", "entrapped", "rolled over", "no path",
        "timeout", "other failures"] + [label for _, label in MEANS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    shown = ("success", "entrapped", "rolled_over", "no_path", "timeout")
    for r in rows:
        other = sum(r[f"n_{o}"] for o in OUTCOMES if o not in shown)
        cells = [r["agent"]] + ([r["family"]] if family else []) + [str(r["episodes"]),
                 interval_text(r["success_rate"], r["success_low"], r["success_high"]),
                 f"{r['spl']:.2f}", str(r["n_entrapped"]), str(r["n_rolled_over"]),
                 str(r["n_no_path"]), str(r["n_timeout"]), str(other)]
        cells += [interval_text(r[k], r[f"{k}_low"], r[f"{k}_high"]) for k, _ in MEANS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(records: list[dict[str, Any]], out_dir: Path) -> list[Path]:
    """CSV and Markdown of ``records`` under ``out_dir``; returns the paths (the plots are
    :func:`marstta.viz.bench_plots.write_plots`)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / "summary.md"
    suites = sorted({r.get("spec", {}).get("suite", "") for r in records} - {""})
    suite = f"Suite: {', '.join(suites)}.\n\n" if suites else ""
    per_family = ""
    if len({family_of(r) for r in records}) > 1:
        per_family = ("\n## Per task family\n\n"
                      + markdown_table(aggregate(records, by_family=True)) + "\n")
    md.write_text("# Benchmark summary\n\n" + suite + code_line(records) + "\n\n"
                  + markdown_table(aggregate(records)) + "\n" + per_family)
    return [write_csv(records, out_dir / "episodes.csv"), md]


def code_line(records: list[dict[str, Any]]) -> str:
    """One sentence naming the code version(s) of ``records`` (version, commit,
    uncommitted changes), counted."""
    versions: dict[tuple, int] = {}
    for r in records:
        c = r.get("code") or {}
        key = (c.get("version"), c.get("commit"), c.get("changes"))
        versions[key] = versions.get(key, 0) + 1
    parts = [f"{n} episodes by marstta {v or 'of unknown version'}"
             + (f" at commit {commit[:10]}" if commit else "")
             + (f" with uncommitted changes {changes}" if changes else "")
             for (v, commit, changes), n in versions.items()]
    return "Code: " + "; ".join(parts) + "." if parts else "Code: no episodes."
