"""Write the board: a static site that opens from disk (``file://``) and loads nothing
from the network.

Layout of ``SITE/``::

    index.html            the leaderboard (sortable), the code versions, skipped files
    failures.html         each row's failed episodes by outcome and last replan reason
    episodes/<key>.html   one page per episode: map, plans, trajectory, timeline, replans
    tasks/<task>.html     one page per task: every agent's trajectory over one map
    maps/*.png            the tasks' maps and the perceived Navcam maps
    board.js, board.css   the viewer (vanilla JavaScript drawing SVG; package data)

Each page holds its data in one ``<script>`` (``window.BOARD``), so that no page reads
another file by script (browsers refuse that under ``file://``).
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import asdict
from importlib import resources
from pathlib import Path
from typing import Any

from marstta.bench.provenance import code_version
from marstta.bench.report import code_line
from marstta.bench.stats import outcome_of
from marstta.viz.bench_plots import OUTCOME_COLOURS

from .maps import perceived_pngs, task_map
from .records import (
    failures,
    last_reason,
    leaderboard,
    load_records,
    page_names,
    perception,
    task_family,
    task_key,
)

#: Leaderboard columns: (key of the row's ``cells``, heading).
COLUMNS = (("agent", "agent"), ("perception", "perception"), ("suite", "suite"),
           ("family", "family"), ("difficulty", "difficulty"), ("episodes", "episodes"),
           ("success", "success [95% CI]"), ("spl", "SPL"), ("entrapped", "entrapped"),
           ("rolled_over", "rolled over"), ("no_path", "no path"), ("timeout", "timeout"),
           ("time_to_goal_s", "time to goal (s, successes) [95% CI]"),
           ("wall_time_s", "wall time per episode (s) [95% CI]"),
           ("failed", "failed episodes"))
#: Record fields an episode page needs, and what it cannot show without each.
REPLAY_FIELDS = (("trace", "the timeline and the slip colours of the trajectory"),
                 ("plans", "the adopted plans"),
                 ("collision_steps", "the collision markers"),
                 ("terrain", "the map (the terrain's seed)"))
#: Record fields left out of an episode page's data (shown otherwise or too large).
_OMITTED = ("perceived_map", "traceback", "_run")


def _clean(value: Any) -> Any:
    """``value`` with non-finite floats as None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def _page(path: Path, title: str, kind: str, data: dict[str, Any], root: str) -> Path:
    """Write the HTML page of ``kind`` at ``path`` with ``data`` (``root``: the relative
    way to the site's top, "" or "../")."""
    blob = json.dumps(_clean({"kind": kind, "root": root, "outcome_colours": OUTCOME_COLOURS,
                              **data}), separators=(",", ":"))
    blob = blob.replace("</", "<\\/")  # the data cannot close its script element
    title = title.replace("&", "&amp;").replace("<", "&lt;")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
        f"<title>{title}</title>\n<link rel=\"stylesheet\" href=\"{root}board.css\">\n"
        f"</head><body><div id=\"app\"></div>\n<script>window.BOARD = {blob};</script>\n"
        f"<script src=\"{root}board.js\"></script>\n</body></html>\n")
    return path


def _summary(record: dict[str, Any], page: str) -> dict[str, Any]:
    """What a list of episodes shows of one."""
    spec = record["spec"]
    events = record.get("replan_events") or []
    last = events[-1] if events else None
    return {"page": page, "agent": spec["agent"], "seed": spec["seed"],
            "difficulty": spec["difficulty"], "perception": perception(record),
            "outcome": outcome_of(record), "reason": last_reason(record),
            "message": (last or {}).get("message") or record.get("error") or "",
            "driven_m": record.get("path_length_m"), "left_m": record.get("final_distance_m"),
            "task": task_key(record)}


def _track(record: dict[str, Any]) -> dict[str, Any]:
    """The driven track of a record: ``x``, ``y`` and ``slip`` (None when not recorded)."""
    trace = record.get("trace")
    if isinstance(trace, dict) and trace.get("x"):
        return {"x": trace["x"], "y": trace["y"], "slip": trace.get("slip")}
    xy = record.get("trajectory") or []
    return {"x": [p[0] for p in xy], "y": [p[1] for p in xy], "slip": None}


#: What the board writes into its folder; an earlier board's are replaced.
_WRITTEN = ("index.html", "failures.html", "board.js", "board.css", "episodes", "tasks", "maps")


def _clear(out: Path) -> None:
    """Make ``out`` an empty board folder: an earlier board's pages are removed (so that no
    page of an episode no longer given stays); a folder with anything else in it is
    refused with ``ValueError`` rather than written into."""
    if out.exists():
        if not out.is_dir():
            raise ValueError(f"--out {out} is a file, not a folder")
        other = sorted(p.name for p in out.iterdir() if p.name not in _WRITTEN)
        if other:
            raise ValueError(f"--out {out} holds other files than a board's ({other[:3]}); "
                             f"give a new or a board's folder")
        for name in _WRITTEN:
            path = out / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
    out.mkdir(parents=True, exist_ok=True)


def build_board(folders: list[str | Path], out: str | Path) -> dict[str, Any]:
    """Write the board of the results ``folders`` (``marstta bench --out`` folders) into
    ``out``; returns counts (``episodes``, ``tasks``, ``rows``, ``skipped``) and the
    index page's path. ``ValueError`` when a folder holds no record (see
    :func:`.records.load_records`) or ``out`` holds other files than a board's."""
    loaded = load_records(folders)
    records = loaded.records
    out = Path(out)
    _clear(out)
    static = resources.files("marstta.board") / "static"
    for name in ("board.js", "board.css"):
        shutil.copyfile(str(static / name), out / name)
    rows = leaderboard(records)
    names = page_names(records)
    row_of = {i: row["id"] for row in rows for i in row["members"]}
    here = code_version()

    tasks: dict[str, list[int]] = {}
    for i, r in enumerate(records):
        tasks.setdefault(task_key(r), []).append(i)
    maps = {}
    for task, members in tasks.items():
        # the map of the task's first record that names its terrain
        named = [i for i in members if isinstance(records[i].get("terrain"), dict)]
        maps[task] = task_map(records[named[0] if named else members[0]], out / "maps", task)

    for i, r in enumerate(records):
        task = task_key(r)
        missing = [f"{what} (no {name})" for name, what in REPLAY_FIELDS if name not in r]
        perceived = None
        if perception(r) == "navcam":
            perceived = {"note": "The record holds no perceived map."}
            if isinstance(r.get("perceived_map"), dict):
                try:
                    files, extent = perceived_pngs(r["perceived_map"], out / "maps",
                                                   f"{names[i]}_perceived")
                    perceived = {"files": files, "extent": extent, "note": ""}
                except ValueError as exc:
                    perceived = {"note": f"The perceived map is not shown: {exc}."}
        record = {k: v for k, v in r.items() if k not in _OMITTED}
        _page(out / "episodes" / f"{names[i]}.html",
              f"{r['spec']['agent']} on {task}", "episode",
              {"record": record, "map": asdict(maps[task]), "perceived": perceived,
               "missing": missing, "task": task, "row": row_of[i],
               "family": task_family(r), "stale": r.get("code") != here,
               "code": code_line([r])}, "../")

    for task, members in tasks.items():
        first = records[members[0]]
        _page(out / "tasks" / f"{task}.html", f"task {task}", "task",
              {"task": task, "map": asdict(maps[task]), "start": first.get("start"),
               "goal": first.get("goal"), "family": task_family(first),
               "suite": first["spec"].get("suite") or "",
               "episodes": [{**_summary(records[i], names[i]), "track": _track(records[i])}
                            for i in members]}, "../")

    summaries = [_summary(r, names[i]) for i, r in enumerate(records)]
    board_rows = [{k: row[k] for k in ("id", "cells", "stale", "mixed", "code")}
                  for row in rows]
    _page(out / "failures.html", "MarsTTA board: failures", "failures",
          {"rows": board_rows, "failures": failures(records, rows), "episodes": summaries},
          "")
    index = _page(out / "index.html", "MarsTTA board", "index",
                  {"columns": COLUMNS, "rows": board_rows, "code": code_line(records),
                   "current": here, "folders": [str(f) for f in folders],
                   "skipped": loaded.skipped, "tasks": sorted(tasks)}, "")
    return {"episodes": len(records), "tasks": len(tasks), "rows": len(rows),
            "skipped": len(loaded.skipped), "index": index}
