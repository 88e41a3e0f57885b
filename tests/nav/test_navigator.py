"""The navigator's cost map: its own TTA window, the rover's footprint from the env."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from marstta.core.classes import TerrainClass
from marstta.core.grid import ELEVATION, LABEL
from marstta.core.rover import RoverSpec
from marstta.envs.perception import GroundTruthMap
from marstta.envs.terrain import Terrain
from marstta.nav import Navigator, NavigatorParams
from marstta.tta import TTAParams, gep_cost, terrain_features

RES = 0.1


def fake_env(rover: RoverSpec | None = None) -> SimpleNamespace:
    """What a navigator reads of ``MarsTTA-v0``: 20 m of flat soil with a 0.3 m block, the
    goal a quarter circle of 8 m radius to the left of :func:`start_obs`."""
    h = np.zeros((200, 200))
    h[145:155, 145:155] = 0.3
    terrain = Terrain(height=h, labels=np.full(h.shape, TerrainClass.SOIL, np.uint8),
                      resolution=RES)
    env = SimpleNamespace(config=SimpleNamespace(perception="ground_truth", control_dt_s=0.2),
                          perception=GroundTruthMap(terrain, RES), goal=np.array([11.0, 11.0]),
                          rover=RoverSpec() if rover is None else rover,
                          set_planned_path=lambda path: None)
    env.unwrapped = env
    return env


def start_obs() -> dict:
    state = np.zeros(13, np.float32)
    state[:2], state[6] = (3.0, 3.0), 1.0  # at (3, 3) facing +x (sin yaw 0, cos yaw 1)
    return {"state": state}


def test_the_navigator_analyses_with_its_own_window():
    wide = TTAParams(window_m=1.5)
    navs = {}
    for name, tta in (("default", TTAParams()), ("wide", wide)):
        nav = Navigator(replace(NavigatorParams(), tta=tta))
        nav.reset(fake_env(), start_obs(), {})
        navs[name] = nav.cost_map(0.0, 0.0)
    grid = fake_env().perception.grid
    expect = gep_cost(terrain_features(grid[ELEVATION], RES, params=wide), grid[LABEL], wide)
    np.testing.assert_array_equal(navs["wide"], expect)
    np.testing.assert_array_equal(navs["default"], grid["cost"])
    # the step of a wider window reaches farther from the block
    assert (navs["wide"] >= 1.0).sum() > 1.5 * (navs["default"] >= 1.0).sum()


def test_the_plan_is_for_the_env_rover():
    rover = RoverSpec(min_turn_radius_m=8.0)
    nav = Navigator()
    nav.reset(fake_env(rover), start_obs(), {})
    path = nav.path
    assert path is not None and len(path) > 2
    ds = np.hypot(*np.diff(path[:, :2], axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(path[:, 2]))))
    assert (turn[ds > 1e-6] / ds[ds > 1e-6]).max() <= 1.001 / rover.min_turn_radius_m
