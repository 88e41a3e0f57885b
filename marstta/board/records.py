"""The board's view of benchmark records: loading, the leaderboard rows, tasks, failures.

Every number comes from :mod:`marstta.bench.stats` (:func:`aggregate`, :func:`outcome_of`,
:func:`spl`), so the leaderboard equals ``summary.md`` of the same records.
"""

from __future__ import annotations

import hashlib
import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marstta.bench.provenance import code_version
from marstta.bench.report import code_line, interval_text
from marstta.bench.runner import load_result
from marstta.bench.stats import OUTCOMES, aggregate, outcome_of


@dataclass
class Loaded:
    """Records of the results folders given, and the files skipped with the reason."""

    records: list[dict[str, Any]]
    skipped: list[tuple[str, str]] = field(default_factory=list)


def _check(record: Any) -> str | None:
    """Why ``record`` cannot be shown, or None."""
    if not isinstance(record, dict):
        return "not a JSON object"
    spec = record.get("spec")
    if not isinstance(spec, dict) or not all(
            isinstance(spec.get(k), t) for k, t in (("agent", str), ("seed", int),
                                                     ("difficulty", str))):
        return "no spec with agent, seed and difficulty"
    try:
        outcome_of(record)
    except ValueError as exc:
        return str(exc)
    return None


def load_records(folders: list[str | Path]) -> Loaded:
    """The records under ``<folder>/episodes/*.json`` of each folder, each with
    ``_run`` (the folder's index). A file that is not JSON or not an episode record is
    skipped and listed; a folder that is missing or holds no record raises
    ``ValueError`` naming it."""
    loaded = Loaded([])
    for run, folder in enumerate(folders):
        folder = Path(folder)
        files = sorted((folder / "episodes").glob("*.json"))
        if not folder.is_dir() or not files:
            raise ValueError(f"{folder} holds no episode records ({folder}/episodes/*.json): "
                             f"give the --out folder of a marstta bench run")
        for path in files:
            record = load_result(path)
            why = "unreadable or not JSON" if record is None else _check(record)
            if why is not None:
                loaded.skipped.append((str(path), why))
                continue
            record["_run"] = run
            loaded.records.append(record)
    if not loaded.records:
        raise ValueError(f"no readable episode record in {', '.join(map(str, folders))} "
                         f"({len(loaded.skipped)} files skipped)")
    return loaded


def task_family(record: dict[str, Any]) -> str:
    """The record's task family (``any`` unless its env says otherwise)."""
    env = record.get("env_config") or record["spec"].get("env") or {}
    return str(env.get("task_family", "any"))


def perception(record: dict[str, Any]) -> str:
    return str(record["spec"].get("perception", "ground_truth"))


def row_key(record: dict[str, Any]) -> tuple[str, ...]:
    """(agent, perception, suite, family, difficulty): one leaderboard row."""
    spec = record["spec"]
    return (spec["agent"], perception(record), spec.get("suite") or "",
            task_family(record), spec["difficulty"])


def task_key(record: dict[str, Any]) -> str:
    """File-name-safe id of the record's task: the same suite, family, difficulty,
    perception, seed and env overrides meet every agent with the same terrain and goal."""
    spec = record["spec"]
    settings = json.dumps({"suite": spec.get("suite") or "", "env": spec.get("env") or {}},
                          sort_keys=True)
    digest = hashlib.sha1(settings.encode()).hexdigest()[:8]
    return f"{spec['difficulty']}__{perception(record)}__s{spec['seed']:06d}__{digest}"


def page_names(records: list[dict[str, Any]]) -> list[str]:
    """A unique page name per record: its key, with its run's index when two folders
    hold the same key."""
    counts: dict[str, int] = defaultdict(int)
    for r in records:
        counts[r.get("key", "")] += 1
    names = []
    for i, r in enumerate(records):
        key = r.get("key") or f"episode{i}"
        names.append(key if counts[key] == 1 else f"{key}__run{r['_run']}")
    return names


def _version(record: dict[str, Any]) -> tuple:
    c = record.get("code") or {}
    return (c.get("version"), c.get("commit"), c.get("changes"))


def leaderboard(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (agent, perception, suite, family, difficulty): the :func:`aggregate`
    row of its records with ``cells`` (column -> ``[sort value, text]``), ``id``, its
    records' indices and its code marks (``stale``: some record is of other code than
    this one, as the runner would refuse it; ``mixed``: the records are of several
    code versions)."""
    groups: dict[tuple, list[int]] = defaultdict(list)
    for i, r in enumerate(records):
        groups[row_key(r)].append(i)
    here = code_version()
    rows = []
    for n, (key, members) in enumerate(sorted(groups.items())):
        recs = [records[i] for i in members]
        (row,) = aggregate(recs)
        agent, perceived, suite, family, difficulty = key
        versions = {_version(r) for r in recs}
        stale = sum(r.get("code") != here for r in recs)
        success = interval_text(row["success_rate"], row["success_low"], row["success_high"])
        cells = {
            "agent": [agent, agent], "perception": [perceived, perceived],
            "suite": [suite, suite or "-"], "family": [family, family],
            "difficulty": [difficulty, difficulty],
            "episodes": [row["episodes"], str(row["episodes"])],
            "success": [row["success_rate"], success],
            "spl": [row["spl"], f"{row['spl']:.2f}"],
            **{name: [row[f"n_{name}"], str(row[f"n_{name}"])]
               for name in ("entrapped", "rolled_over", "no_path", "timeout")},
            **{name: [row[name], interval_text(row[name], row[f"{name}_low"],
                                               row[f"{name}_high"])]
               for name in ("time_to_goal_s", "wall_time_s")},
            "failed": [row["episodes"] - row["n_success"],
                       str(row["episodes"] - row["n_success"])],
        }
        rows.append({"id": f"row{n}", "key": list(key), "members": members, "cells": cells,
                     "aggregate": row, "stale": stale, "mixed": len(versions) > 1,
                     "code": code_line(recs)})
    return rows


def last_reason(record: dict[str, Any]) -> str:
    """The reason of the record's last replan entry, or why there is none."""
    events = record.get("replan_events")
    if events is None:
        return "no replan record"
    return events[-1]["reason"] if events else "no replan"


def failures(records: list[dict[str, Any]], rows: list[dict[str, Any]]
             ) -> list[dict[str, Any]]:
    """Per leaderboard row with failed episodes: ``{"row": id, "outcomes": {outcome:
    {last replan reason: [record index, ...]}}}``, outcomes in ``OUTCOMES`` order."""
    out = []
    for row in rows:
        grouped: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(list))
        for i in row["members"]:
            outcome = outcome_of(records[i])
            if outcome != "success":
                grouped[outcome][last_reason(records[i])].append(i)
        if grouped:
            out.append({"row": row["id"], "outcomes": {o: dict(grouped[o]) for o in OUTCOMES
                                                       if o in grouped}})
    return out
