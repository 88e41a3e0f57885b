"""Suite v2: frozen tasks shipped as data, their terrains checked by digest."""

from __future__ import annotations

import json

import numpy as np
import pytest
from families import Family, family_size

from marstta.assets import asset_path
from marstta.bench import FrozenSuite, get_suite, run_benchmark
from marstta.bench.episode import run_episode
from marstta.bench.report import write_report
from marstta.bench.spec import EpisodeSpec
from marstta.envs.config import MarsTTAConfig
from marstta.envs.mars_env import MarsTTAEnv, terrain_sha256
from marstta.envs.tasks import TASK_FAMILIES
from marstta.envs.terrain import generate_terrain

#: Tasks per family and difficulty that the suite claims (docs/architecture.md).
SIZES = {"dev": 10, "test": 25}


def test_v2_loads_with_the_counts_splits_and_families_claimed():
    suite = get_suite("v2")
    assert isinstance(suite, FrozenSuite) and (suite.name, suite.version) == ("v2", 2)
    assert suite.families == ("crossing", "hazard")
    assert suite.difficulties == ("sand_field", "medium")
    assert set(suite.families) <= set(TASK_FAMILIES)
    for split, size in SIZES.items():
        tasks = suite.tasks_of(split)
        assert len(tasks) == size * 4
        for f in suite.families:
            for d in suite.difficulties:
                group = [t for t in tasks if (t.family, t.difficulty) == (f, d)]
                assert len(group) == size and len({t.seed for t in group}) == size
    dev = {t.seed for t in suite.tasks_of("dev")}
    assert not dev & {t.seed for t in suite.tasks_of("test")}  # never tuned on
    assert not dev & set(get_suite("v1").dev + get_suite("v1").test)
    size = MarsTTAConfig().terrain_size_m
    for t in suite.tasks:
        assert all(2.0 <= v <= size - 2.0 for v in (*t.start[:2], *t.goal))
    assert "crossing tasks: 10 on sand_field, 10 on medium" in suite.describe("dev")
    assert "the first 2 tasks of each group" in suite.describe("test", 2)


def test_v2_terrains_match_their_digests():
    """A sample: the first task of every split, family and difficulty (8 terrains, about
    0.5 s each on one core; ``scripts/make_suite_v2.py --check`` regenerates them all,
    tasks included)."""
    suite = get_suite("v2")
    cfg = MarsTTAConfig()
    for split in SIZES:
        firsts = suite.tasks_of(split, first=1)
        assert len(firsts) == 4
        for t in firsts:
            terrain = generate_terrain(t.seed, cfg.terrain_size_m, cfg.terrain_resolution_m,
                                       t.difficulty)
            assert terrain_sha256(terrain) == t.terrain_sha256, (split, t.family, t.seed)


def test_specs_carry_the_frozen_task_and_the_env_runs_it_exactly():
    suite = get_suite("v2")
    specs = suite.specs(["straight", "hybrid_gep"], "dev", first=1)
    assert len(specs) == 2 * 4
    assert [s.env["task_family"] for s in specs[::2]] == ["crossing", "crossing", "hazard",
                                                           "hazard"]
    t = suite.tasks_of("dev", first=1)[0]
    spec = specs[0]
    assert spec.suite == "v2/dev" and spec.seed == t.seed and spec.difficulty == t.difficulty
    assert spec.reset_options() == {"terrain_seed": t.seed, **t.reset_task()}
    env = MarsTTAEnv(difficulty=spec.difficulty, **spec.env)
    try:
        env.reset(seed=spec.seed, options=spec.reset_options())
        np.testing.assert_array_equal(env.task.start, t.start)
        np.testing.assert_array_equal(env.goal, t.goal)
        assert env.terrain.seed == t.seed
    finally:
        env.close()
    # old specs stay valid, and keep their keys
    plain = EpisodeSpec(agent="a", seed=3)
    assert plain.reset_options() is None and EpisodeSpec(**plain.to_dict()) == plain
    assert plain.key == EpisodeSpec(agent="a", seed=3, task={}).key
    with pytest.raises(ValueError, match="task must hold"):
        EpisodeSpec(agent="a", seed=3, task={"start": [1, 2, 0]})


def test_driving_the_straight_line_of_a_hazard_task_entraps_the_rover():
    """The ``straight`` agent on v2's dev hazard tasks (drawn by the sampler, frozen): each
    ends entrapped or rolled over. Members: the first 2 tasks of each difficulty
    (``MARSTTA_FAMILY=N``: the first N/2 of each, at most 10). Pass rate: 20/20 (all 20
    dev hazard tasks entrapped, AMD EPYC; the run of docs/benchmarks.md, section
    suite_v2)."""
    n = min(10, max(1, family_size(4) // 2))
    hazard = [s for s in get_suite("v2").specs(["straight"], "dev")
              if s.env["task_family"] == "hazard"]
    members = {f"{s.difficulty} {s.seed}": s for d in ("sand_field", "medium")
               for s in [h for h in hazard if h.difficulty == d][:n]}
    runs = Family.run("straight on hazard tasks", list(members),
                      lambda m: run_episode(members[m]))

    def check(r):
        assert r["outcome"] in ("entrapped", "rolled_over"), (r["outcome"],
                                                              r["path_length_m"])
    runs.require(check)


def corrupt_copy(tmp_path, edit) -> FrozenSuite:
    doc = json.loads(asset_path("suites", "v2.json").read_text())
    edit(doc)
    path = tmp_path / "v2.json"
    path.write_text(json.dumps(doc))
    return FrozenSuite.load(path)


def test_a_terrain_digest_mismatch_is_refused_at_run_time(tmp_path):
    def flip(doc):
        d = doc["tasks"][0]["terrain_sha256"]
        doc["tasks"][0]["terrain_sha256"] = ("0" if d[0] != "0" else "1") + d[1:]

    spec = corrupt_copy(tmp_path, flip).specs(["straight"], "dev", first=1)[0]
    env = MarsTTAEnv(difficulty=spec.difficulty, **spec.env)
    try:
        with pytest.raises(ValueError, match="terrain digest mismatch"):
            env.reset(seed=spec.seed, options=spec.reset_options())
    finally:
        env.close()
    (record,) = run_benchmark([spec], tmp_path / "out", workers=1)
    assert record["status"] == "error" and "terrain digest mismatch" in record["error"]


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(format="other"), "not a MarsTTA suite"),
    (lambda d: d.update(format_version=9), "format version"),
    (lambda d: d.pop("tasks"), "lacks"),
    (lambda d: d.update(version="two"), "bad header"),
    (lambda d: d["tasks"][0].update(split="val"), "split must be"),
    (lambda d: d["tasks"][0].pop("goal"), "must hold exactly"),
    (lambda d: d["tasks"][0].update(start=[1.0, "x", 0.0]), "task 0"),
    (lambda d: d["tasks"][0].update(seed=-1), "seed must be"),
    (lambda d: d["tasks"][0].update(terrain_sha256="abc"), "64 hex"),
    (lambda d: d["tasks"][0].update(family="scenic"), "outside its families"),
])
def test_a_corrupt_suite_file_is_refused_clearly(tmp_path, edit, message):
    with pytest.raises(ValueError, match=message):
        corrupt_copy(tmp_path, edit)


def test_bad_names_are_refused_clearly(tmp_path):
    suite = get_suite("v2")
    with pytest.raises(ValueError, match="split must be"):
        suite.specs(["a"], "train")
    with pytest.raises(ValueError, match="first must be"):
        suite.tasks_of("dev", first=11)
    with pytest.raises(ValueError, match="fixes the task family"):
        suite.specs(["a"], "dev", env={"task_family": "any"})
    with pytest.raises(ValueError, match="unknown suite"):
        get_suite("v3")
    with pytest.raises(ValueError, match="task_family"):
        MarsTTAConfig(task_family="scenic")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        FrozenSuite.load(tmp_path / "bad.json")


def test_the_summary_has_a_table_per_family(tmp_path):
    def record(agent, family, outcome, seed):
        return {"key": f"{agent}-{family}-{seed}", "status": "ok", "outcome": outcome,
                "success": outcome == "success",
                "spec": {"agent": agent, "seed": seed, "difficulty": "medium",
                         "suite": "v2/dev", "env": {"task_family": family}}}

    records = [record("straight", "crossing", "success", 0),
               record("straight", "hazard", "entrapped", 1),
               record("straight", "hazard", "entrapped", 2)]
    text = write_report(records, tmp_path)[1].read_text()
    assert "## Per task family" in text
    assert "| straight | crossing | 1 | 1.00" in text
    assert "| straight | hazard | 2 | 0.00" in text
    assert "family" in (tmp_path / "episodes.csv").read_text().splitlines()[0]
