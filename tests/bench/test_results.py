"""The computed text of docs/results.md: every number comes from the records."""

from __future__ import annotations

import re

import pytest

from marstta.bench.results import (
    failure_table,
    forward_only,
    headline,
    per_difficulty,
    perception_cost,
    replan_table,
    rl_targets,
    targets_table,
)
from marstta.bench.stats import replan_summary


def record(agent: str, outcome: str, seed: int = 0, difficulty: str = "medium",
           events: list[dict] | None = None, **fields) -> dict:
    r = {"key": f"{agent}-{difficulty}-{seed}", "status": "ok", "outcome": outcome,
         "success": outcome == "success", "spec": {"agent": agent, "seed": seed,
                                                   "difficulty": difficulty, "suite": "v1/test"},
         "path_length_m": 20.0, "reference_length_m": 18.0, "straight_line_m": 25.0,
         "wall_time_s": 90.0, "replan_events": events or []}
    r.update(fields)
    return r


def run(agent: str, outcomes: list[str], **fields) -> list[dict]:
    return [record(agent, o, seed=i, **fields) for i, o in enumerate(outcomes)]


def event(reason: str, result: str, mode: str = "", cusps: int = 0) -> dict:
    return {"step": 0, "reason": reason, "result": result, "mode": mode, "length_m": 10.0,
            "cusps": cusps, "expansions": 100, "time_s": 0.1, "message": ""}


def test_the_headline_counts_the_records():
    records = (run("hybrid_gep", ["success"] * 9 + ["timeout"])
               + run("straight", ["success"] * 4 + ["entrapped"] * 6)
               + run("hybrid_geom", ["entrapped"] * 3 + ["success"] * 7))
    text = headline(records, "With the Navcam map")
    assert "`hybrid_gep`) reached the goal in 9 of 10 (90 %" in text
    assert "straight-to-goal in 4 of 10 (40 %" in text
    assert "Geometry-only planners were entrapped in 3 of 10 (30 %" in text
    records[0]["outcome"], records[0]["success"] = "entrapped", False
    assert "reached the goal in 8 of 10" in headline(records, "x")
    assert "`hybrid_gep` in 1 of 10" in headline(records, "x")


def test_targets_are_judged_on_the_measured_numbers():
    hazard = {"env_config": {"task_family": "hazard"}}
    navcam = (run("hybrid_gep", ["success"] * 9 + ["no_path"], cross_track_p90_m=0.2))
    truth = (run("hybrid_gep", ["success"] * 18 + ["timeout", "rolled_over"])
             + run("straight", ["success"] * 6 + ["entrapped"] * 4)
             + run("straight", ["success"] + ["entrapped"] * 9, difficulty="hazard_tasks",
                   **hazard)
             + run("astar_geom", ["entrapped"] * 2 + ["success"] * 8))
    table = targets_table(navcam, truth)
    rows = {line.split("|")[1].strip(): line for line in table.splitlines()[2:]}
    gep = rows["hybrid_gep success, Navcam + learned classifier"]
    assert gep.endswith("| 0.90 (9 of 10) | yes |")
    assert "0.35 (7 of 20) | yes |" in rows["straight-to-goal success (the tasks need a planner)"]
    assert "0.10 (1 of 10) | no |" in rows["straight-to-goal success on `hazard` (near 0)"]
    assert "0.20 (2 of 10) | no |" in rows[
        "geometry-only planners entrapped (the tasks need the classes)"]
    assert "0.90 (18 of 20) | no |" in rows["hybrid_gep success, ground truth"]
    assert "0.05 (1 of 20) | no |" in rows["hybrid_gep entrapped or rolled over, ground truth"]
    assert "0.10 (1 of 10) | no |" in rows["hybrid_gep no path, Navcam"]
    assert "0.20 (10 episodes) | yes |" in rows[
        "hybrid_gep cross-track p90 (m; median of the episodes' p90), Navcam"]
    assert "not recorded | n/a |" in rows[
        "hybrid_gep cross-track p90 (m; median of the episodes' p90), ground truth"]
    spl_row = rows["hybrid_gep SPL, Navcam + learned classifier"]
    assert re.search(r"\| 0\.81 \(10 episodes\) \| yes \|", spl_row)  # 9 * 18/20 / 10
    wall = [line for line in table.splitlines() if "wall time" in line][0]
    assert "| 90 s | yes |" in wall


def test_per_difficulty_and_the_cost_of_perception():
    truth = (run("hybrid_gep", ["success", "success"], difficulty="medium")
             + run("hybrid_gep", ["success", "entrapped"], difficulty="sand_field"))
    navcam = (run("hybrid_gep", ["success", "timeout"], difficulty="medium")
              + run("hybrid_gep", ["entrapped"], difficulty="sand_field"))
    table = per_difficulty(truth)
    assert "| hybrid_gep | 2/2 | 0 | 1/2 | 1 |" in table
    cost = perception_cost(navcam, truth)
    assert "| hybrid_gep | 3 | 1 | 3 | 1 | 0 |" in cost  # the three tasks both ran


def test_replan_summary_counts_reasons_modes_and_recovery():
    events = [event("start", "new", "forward", cusps=2), event("distance", "kept", "forward"),
              event("stall", "backout", "retrace"), event("recovery", "new", "widened", cusps=4),
              event("deviation", "start_occupied"), event("deviation", "backout", "retrace"),
              event("attitude", "backout", "back_down"), event("retry", "failed")]
    records = [record("hybrid_gep", "success", events=events, cross_track_p90_m=0.1),
               record("hybrid_gep", "timeout", seed=1, events=events[:2],
                      cross_track_p90_m=0.3),
               record("straight", "success")]
    (row,) = replan_summary(records)
    assert row["episodes"] == 2 and row["plans_per_episode"] == 3.0
    assert row["reasons"] == {"start": 2, "distance": 2, "recovery": 1, "retry": 1}
    assert row["modes"] == {"forward": 2, "widened": 1}
    assert (row["kept"], row["failed"], row["backouts"]) == (2, 1, 3)
    assert row["recoveries"] == {"back_down": 1, "retrace": 2}
    assert row["start_occupied"] == 1
    assert row["mean_cusps"] == (2 + 4 + 2) / 3
    assert row["cross_track_p90_m"] == (pytest.approx(0.2), 0.3)
    table = replan_table(records)
    assert "| hybrid_gep | 2 | 3.0 | start 33 %" in table
    assert "| 1 | 3 (back_down 1, retrace 2) | 2.7 | 0.20 / 0.30 |" in table


def test_forward_only_counts_the_starts_it_could_not_leave():
    truth = (run("hybrid_gep_fwd", ["no_path"] * 3 + ["success"], path_length_m=0.2)
             + run("hybrid_gep", ["success"] * 4))
    text = forward_only(truth)
    assert "reached the goal in 1 of 4" in text and "(`hybrid_gep`) 4 of 4" in text
    assert "In 3 of its 4 tasks" in text


def test_each_failure_of_the_gep_planners_has_a_row_explaining_it():
    boxed = dict(event("distance", "failed"), message="the search exhausted every reachable state")
    records = (run("hybrid_gep", ["success", "no_path", "entrapped"],
                   final_distance_m=7.5,
                   events=[event("start", "new", "reverse"), boxed])
               + run("astar_gep", ["success"] * 2) + run("straight", ["entrapped"]))
    table = failure_table(records)
    rows = [line for line in table.splitlines()[2:]]
    assert len(rows) == 2  # the two failures of hybrid_gep; straight is not a GEP planner
    assert rows[0].startswith("| hybrid_gep | medium 1 | no_path | 20.0 | 7.5 | 2 |")
    assert "distance, failed, no mode: the search exhausted" in rows[0]
    assert failure_table(run("hybrid_gep", ["success"])).startswith("Every episode")


def test_the_plan_results_are_the_navigators():
    from marstta.bench.stats import PLAN_RESULTS
    from marstta.nav.navigator import PLAN_RESULTS as NAV

    assert PLAN_RESULTS == NAV


def test_an_episode_that_raised_is_counted_and_named():
    records = run("hybrid_gep", ["success"]) + [
        {"key": "k", "status": "error", "error": "ValueError: boom", "wall_time_s": 1.0,
         "spec": {"agent": "hybrid_gep", "seed": 7, "difficulty": "medium", "suite": "v1/test"}}]
    assert "1 of 2" in headline(records, "Here")
    row = failure_table(records).splitlines()[2]
    assert row.startswith("| hybrid_gep | medium 7 | error |") and "ValueError: boom" in row


def test_rl_targets_compare_with_straight_to_goal():
    straight = run("straight", ["success"] * 4 + ["entrapped"] * 4 + ["timeout"] * 2)
    good = run("ppo", ["success"] * 7 + ["entrapped"] * 2 + ["timeout"])
    text = rl_targets(straight + good)
    # success 0.7 >= 0.4 + 0.25; entrapments 2 <= 0.5 x 4
    assert "| 0.70 (7/10) | yes |" in text and "| 2 | yes |" in text
    weak = run("ppo", ["success"] * 6 + ["entrapped"] * 3 + ["timeout"])
    text = rl_targets(straight + weak)
    assert "| 0.60 (6/10) | no |" in text and "| 3 | no |" in text
    assert "no ppo" in rl_targets(straight)
