"""The tables of a suite v2 run, per task family, into docs/benchmarks.md.

    marstta bench --agents straight,hybrid_gep --suite v2 --split dev --workers 1 \
        --out results/v2-dev
    python scripts/suite_v2_table.py results/v2-dev [--no-write]

Prints the tables and writes the "suite_v2" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmd import machine_line, write_section

from marstta.bench import aggregate
from marstta.bench.report import markdown_table
from marstta.bench.results import per_difficulty, scope
from marstta.bench.runner import load_results
from marstta.bench.stats import OUTCOMES, family_of, outcome_of


def outcome_counts(records: list[dict]) -> str:
    """Every outcome per agent and task family, counted."""
    keys = sorted({(r["spec"]["agent"], family_of(r)) for r in records})
    shown = [o for o in OUTCOMES if any(outcome_of(r) == o for r in records)]
    lines = ["| agent | family | " + " | ".join(shown) + " |", "|---|---|" + "---|" * len(shown)]
    for agent, family in keys:
        mine = [outcome_of(r) for r in records
                if (r["spec"]["agent"], family_of(r)) == (agent, family)]
        lines.append(f"| {agent} | {family} | " + " | ".join(str(mine.count(o)) for o in shown)
                     + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="the results folder of the run")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    records = load_results(args.results)
    if not records:
        raise SystemExit(f"no episode records under {args.results}")
    split = sorted({r["spec"].get("suite", "") for r in records})
    md = "\n".join([
        "## Suite v2 (issue 28): frozen crossing and hazard tasks",
        "",
        f"`marstta bench --agents straight,hybrid_gep --suite v2 --split dev --workers 1` "
        f"then `python scripts/suite_v2_table.py <results>`: {', '.join(split)}, ground-truth "
        "map. " + scope(records),
        "",
        markdown_table(aggregate(records, by_family=True)),
        "",
        "Every outcome:",
        "",
        outcome_counts(records),
        "",
        "Per family and difficulty:",
        "",
        per_difficulty(records),
        "",
        f"Machine: {machine_line()} (when the table was written; the episodes ran before).",
    ])
    print(md)
    if not args.no_write:
        write_section("suite_v2", md)


if __name__ == "__main__":
    main()
