"""Closed-loop navigation: planners driven through MarsTTA-v0's physics.

Each behaviour is judged on every member of a family of start-yaw offsets of about
1e-6 rad (``families.py``), never on one trajectory; each test's docstring gives its pass
rate over 20 members (``MARSTTA_FAMILY=20``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from families import Family, perturbed, yaw_offsets

from marstta.bench.episode import rollout
from marstta.core.classes import TerrainClass
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.envs.terrain import Terrain
from marstta.nav.agents import available_agents, make_agent, register_agent
from marstta.nav.follower import FollowerParams

RES = 0.05
START, GOAL = (3.0, 12.0, 0.0), (33.0, 12.0)


def sand_patch_terrain() -> Terrain:
    """36 x 24 m of flat soil with a 5 x 8 m patch of drift sand across the straight line
    y = 12."""
    ny, nx = int(24 / RES), int(36 / RES)
    labels = np.full((ny, nx), TerrainClass.SOIL, np.uint8)
    x = (np.arange(nx) + 0.5) * RES
    y = (np.arange(ny) + 0.5) * RES
    labels[np.ix_((y > 8.0) & (y < 16.0), (x > 14.0) & (x < 19.0))] = TerrainClass.SAND
    return Terrain(height=np.zeros((ny, nx)), labels=labels, resolution=RES,
                   metadata={SAND_KINDS_KEY: "drift"})


@pytest.fixture(scope="module")
def sand_runs():
    """Each agent's episodes across the sand patch, one per start-yaw offset."""
    terrain = sand_patch_terrain()
    env = gym.make("MarsTTA-v0", edge_margin_m=1.0)

    def run(name):
        return lambda dyaw: rollout(env, make_agent(name), seed=0, options={
            "terrain": terrain, "start": perturbed(START, dyaw), "goal": GOAL})
    try:
        return {name: Family.run(name, yaw_offsets(5), run(name))
                for name in ("hybrid_gep", "hybrid_geom")}
    finally:
        env.close()


def on_sand(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy)
    return (xy[:, 0] > 14.0) & (xy[:, 0] < 19.0) & (xy[:, 1] > 8.0) & (xy[:, 1] < 16.0)


def test_gep_goes_around_the_sand(sand_runs):
    """Pass rate: 20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``,
    2026-12-22)."""
    def check(r):
        assert r["outcome"] == "success", r["outcome"]
        assert not on_sand(r["trajectory"]).any(), "drove on the sand"
        assert r["path_length_m"] > r["straight_line_m"] + 1.0, "no detour"
        # Mars soil: about 1 cm; the drift sand: 3 cm and more
        assert r["max_sinkage_m"] < 0.02, r["max_sinkage_m"]
    sand_runs["hybrid_gep"].require(check, "goes around the sand")


def test_the_rover_turns_as_commanded_in_the_closed_loop(sand_runs):
    """On its turns around the sand the rover achieves at least 80 % of the curvature its
    follower commands (``curvature_tracking``; with the steering servo that chattered it
    could not steer back after a turn; measured 1.006-1.007 over the family). Pass rate:
    20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``, 2026-12-22)."""
    def check(r):
        assert r["curvature_tracking"] is not None, "no turning step"
        assert r["curvature_tracking"] >= 0.8, r["curvature_tracking"]
    sand_runs["hybrid_gep"].require(check, "turns as commanded")


def test_geometry_only_drives_into_the_sand_and_sticks(sand_runs):
    """Pass rate: 20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``,
    2026-12-22)."""
    gep_slip = max(r["mean_slip"] for r in sand_runs["hybrid_gep"].results)

    def check(r):
        assert r["outcome"] == "entrapped", r["outcome"]
        assert on_sand(r["trajectory"][-1:]).all(), "stopped off the sand"
        assert r["max_sinkage_m"] > 0.03, r["max_sinkage_m"]
        assert r["mean_slip"] > gep_slip, (r["mean_slip"], gep_slip)
    sand_runs["hybrid_geom"].require(check, "sticks in the sand")


SLOPE_SAND_Y = 10.0


def side_slope_beside_sand(slope_deg: float = 9.5) -> Terrain:
    """36 x 24 m of Mars soil on a side slope rising along +y by ``slope_deg`` (under the
    10 deg slope threshold), drift sand on the whole width downhill of y = 10 m."""
    ny, nx = int(24 / RES), int(36 / RES)
    y = (np.arange(ny) + 0.5) * RES
    labels = np.full((ny, nx), TerrainClass.SOIL, np.uint8)
    labels[y < SLOPE_SAND_Y] = TerrainClass.SAND
    height = np.tile((y[:, None] - 12.0) * np.tan(np.radians(slope_deg)), (1, nx))
    return Terrain(height=height, labels=labels, resolution=RES,
                   metadata={SAND_KINDS_KEY: "drift"})


def drifting_runs(compensate: bool, members) -> Family:
    """hybrid_gep turning onto a goal 0.8 m (centre) above the sand's edge, the rover
    sliding downhill toward it all the way."""
    env = gym.make("MarsTTA-v0", edge_margin_m=1.0)
    terrain = side_slope_beside_sand()
    follower = FollowerParams(compensate=compensate)
    try:
        return Family.run(f"side slope, compensate={compensate}", members, lambda dyaw: rollout(
            env, make_agent("hybrid_gep", follower=follower), seed=0, options={
                "terrain": terrain, "start": perturbed((3.0, SLOPE_SAND_Y + 2.0, 0.3), dyaw),
                "goal": (33.0, SLOPE_SAND_Y + 0.8)}))
    finally:
        env.close()


def wheels_off_sand(r) -> float:
    """The least clearance (m) of the rover's side from the sand over the trajectory."""
    return float(np.array(r["trajectory"])[:, 1].min() - 0.5 - SLOPE_SAND_Y)


def test_a_rover_drifting_toward_sand_on_a_side_slope_stays_clear():
    """The follower estimates the downhill slide from the rover's motion and steers its
    travel, not its nose, along the plan: it reaches the goal with its side 0.17 m from the
    sand. Without the compensation the rover settles 0.2 m downhill of its plan, puts its
    wheels in the sand (-0.1 m) and ends ``no_path``: the check can fail.

    Pass rate: 20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``, 2026-12-22)."""
    def stays_clear(r):
        assert r["outcome"] == "success", r["outcome"]
        assert wheels_off_sand(r) > 0.05, wheels_off_sand(r)
        assert r["max_sinkage_m"] < 0.02, r["max_sinkage_m"]

    def drifts_in(r):
        assert wheels_off_sand(r) < 0.0, wheels_off_sand(r)
    drifting_runs(True, yaw_offsets(3)).require(stays_clear, "stays clear of the sand")
    drifting_runs(False, yaw_offsets(1)).require(drifts_in, "pure pursuit drifts in")


def test_hybrid_gep_reaches_the_goal_on_the_easy_preset():
    """Over the start-yaw family of the sampled task. Pass rate: 20/20 on AMD EPYC
    (``MARSTTA_FAMILY=20``, 2026-12-22)."""
    env = gym.make("MarsTTA-v0", difficulty="easy", terrain_size_m=20.0,
                   goal_distance_min_m=6.0, goal_distance_max_m=8.0)
    try:
        env.reset(seed=4)
        start, goal = env.unwrapped.task.start, env.unwrapped.task.goal
        runs = Family.run("hybrid_gep on easy", yaw_offsets(5), lambda dyaw: rollout(
            env, make_agent("hybrid_gep"), seed=4,
            options={"start": perturbed(start, dyaw), "goal": goal}))
    finally:
        env.close()

    def check(r):
        assert r["outcome"] == "success", r["outcome"]
        assert r["collisions"] == 0, r["collisions"]
        assert r["time_to_goal_s"] > r["straight_line_m"] / 0.3  # no faster than top speed
        assert 0.9 * r["reference_length_m"] < r["path_length_m"] \
            < 2.0 * r["reference_length_m"], (r["path_length_m"], r["reference_length_m"])
    runs.require(check)


def test_agent_registry():
    assert {"straight", "astar_gep", "hybrid_gep", "astar_geom", "hybrid_geom"} <= set(
        available_agents())
    with pytest.raises(ValueError, match="unknown agent"):
        make_agent("teleport")
    with pytest.raises(ValueError, match="already registered"):
        register_agent("straight", lambda **kw: None)
    with pytest.raises(ValueError, match="perception"):
        make_agent("hybrid_gep", perception="telepathy")
    with pytest.raises(ValueError, match="replan_distance_m"):
        make_agent("hybrid_gep", replan_distance_m=-1.0)


def test_gep_with_navcam_perception_sees_the_sand_and_goes_around():
    """Pass rate: 20/20 start-yaw offsets on AMD EPYC (``MARSTTA_FAMILY=20``,
    2026-12-22); 3 in ``make test``, about 25 s each."""
    terrain = sand_patch_terrain()
    env = gym.make("MarsTTA-v0", edge_margin_m=1.0, perception="navcam", navcam_map_px=384)

    def run(dyaw):
        r = rollout(env, make_agent("hybrid_gep", perception="navcam"), seed=0, options={
            "terrain": terrain, "start": perturbed(START, dyaw), "goal": GOAL})
        seen = env.unwrapped.perception.grid
        r["sand_seen_m2"] = float((seen["label"] == TerrainClass.SAND).sum()
                                  * seen.resolution**2)
        return r
    try:
        runs = Family.run("hybrid_gep with the Navcam", yaw_offsets(3), run)
    finally:
        env.close()

    def check(r):
        assert r["outcome"] == "success", r["outcome"]
        assert not on_sand(r["trajectory"]).any(), "drove on the sand"
        assert r["sand_seen_m2"] > 5.0, r["sand_seen_m2"]  # square metres of sand mapped
    runs.require(check)
