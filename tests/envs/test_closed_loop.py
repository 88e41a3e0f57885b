"""Closed-loop navigation: planners driven through MarsTTA-v0's physics."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from marstta.bench.episode import rollout
from marstta.core.classes import TerrainClass
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.envs.terrain import Terrain
from marstta.nav.agents import available_agents, make_agent, register_agent

RES = 0.05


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
    terrain = sand_patch_terrain()
    options = {"terrain": terrain, "start": (3.0, 12.0, 0.0), "goal": (33.0, 12.0)}
    env = gym.make("MarsTTA-v0", edge_margin_m=1.0)
    try:
        return {name: rollout(env, make_agent(name), seed=0, options=options)
                for name in ("hybrid_gep", "hybrid_geom")}
    finally:
        env.close()


def on_sand(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy)
    return (xy[:, 0] > 14.0) & (xy[:, 0] < 19.0) & (xy[:, 1] > 8.0) & (xy[:, 1] < 16.0)


def test_gep_goes_around_the_sand(sand_runs):
    r = sand_runs["hybrid_gep"]
    assert r["outcome"] == "success", r
    assert not on_sand(r["trajectory"]).any()
    assert r["path_length_m"] > r["straight_line_m"] + 1.0  # the detour
    assert r["max_sinkage_m"] < 0.02  # Mars soil: about 1 cm; the drift sand: 3 cm and more


def test_geometry_only_drives_into_the_sand_and_sticks(sand_runs):
    r = sand_runs["hybrid_geom"]
    assert r["outcome"] == "entrapped", r
    assert on_sand(r["trajectory"][-1:]).all()
    assert r["max_sinkage_m"] > 0.03
    assert r["mean_slip"] > sand_runs["hybrid_gep"]["mean_slip"]


def test_hybrid_gep_reaches_the_goal_on_the_easy_preset():
    env = gym.make("MarsTTA-v0", difficulty="easy", terrain_size_m=20.0,
                   goal_distance_min_m=6.0, goal_distance_max_m=8.0)
    try:
        r = rollout(env, make_agent("hybrid_gep"), seed=4)
    finally:
        env.close()
    assert r["outcome"] == "success", r
    assert r["collisions"] == 0
    assert r["time_to_goal_s"] > r["straight_line_m"] / 0.3  # no faster than top speed
    assert 0.9 * r["reference_length_m"] < r["path_length_m"] < 2.0 * r["reference_length_m"]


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
    options = {"terrain": sand_patch_terrain(), "start": (3.0, 12.0, 0.0), "goal": (33.0, 12.0)}
    env = gym.make("MarsTTA-v0", edge_margin_m=1.0, perception="navcam", navcam_map_px=384)
    try:
        r = rollout(env, make_agent("hybrid_gep", perception="navcam"), seed=0, options=options)
        seen = env.unwrapped.perception.grid
        sand = seen["label"] == TerrainClass.SAND
    finally:
        env.close()
    assert r["outcome"] == "success", r
    assert not on_sand(r["trajectory"]).any()
    assert sand.sum() * seen.resolution**2 > 5.0  # the map holds square metres of sand
