"""Agents that drive ``MarsTTA-v0``, by name, so that the benchmark scores any of them.

An agent has ``reset(env, obs, info)`` (once per episode, before the first action),
``act(obs, info) -> action`` (the env's action, ``Box(-1, 1, (2,))``), ``stats() ->
dict`` (e.g. planning time) and a ``gave_up`` flag (True ends the episode as
``no_path``). Register your own with :func:`register_agent`.

Built in:

=================  ==================================================================
name               agent
=================  ==================================================================
``straight``       drives at the goal, steering toward it (no map)
``astar_geom``     classical A* on the geometry-only cost
``astar_gep``      classical A* on the TTA-GEP cost
``hybrid_geom``    hybrid A* on the geometry-only cost
``hybrid_gep``     hybrid A* on the TTA-GEP cost (the paper's method), with reverse
                   legs where the rover needs them and back-out recovery
``hybrid_gep_fwd`` the paper's planner exactly: forward only (the rover never drives
                   backward), on the paper's cost (no keep-away margin), arcs down
                   to R_mr (no steering reserve)
``ppo``            the shipped PPO policy (:mod:`marstta.rl`), loaded on first use
``ppo_bc``         the shipped PPO policy's warm start alone (its behaviour clone)
=================  ==================================================================

Agents of other packages (``ppo`` and ``ppo_bc`` among them) are plugins: an installed distribution
declares ``name = "module:factory"`` in the ``marstta.agents`` entry-point group (see
``pyproject.toml``), and the module is imported only when the agent is made, so that
listing agents does not import torch.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Protocol

import numpy as np

from marstta.core.rover import RoverSpec
from marstta.planners.margins import PlanningMargins

from .navigator import Navigator, pose_from_state
from .params import NavigatorParams

#: The paper's planner plans at R_mr with no clearance band (``hybrid_gep_fwd``).
PAPER_MARGINS = PlanningMargins(steer_reserve=0.0, clearance_cost=0.0, decay_cost=0.0)


class Agent(Protocol):
    gave_up: bool

    def reset(self, env: Any, obs: dict, info: dict) -> None: ...

    def act(self, obs: dict, info: dict) -> np.ndarray: ...

    def stats(self) -> dict[str, float]: ...


AgentFactory = Callable[..., Agent]
_AGENTS: dict[str, AgentFactory] = {}


def register_agent(name: str, factory: AgentFactory, *, overwrite: bool = False) -> None:
    """Make ``factory(perception=..., **options) -> Agent`` available as ``name``."""
    if not isinstance(name, str) or not name or not name.replace("_", "").isalnum():
        raise ValueError(f"agent name must be letters, digits and '_', got {name!r}")
    if name in _AGENTS and not overwrite:
        raise ValueError(f"agent {name!r} is already registered (pass overwrite=True)")
    _AGENTS[name] = factory


def available_agents() -> list[str]:
    return sorted(_AGENTS)


def make_agent(name: str, perception: str = "ground_truth", **options: Any) -> Agent:
    """A new agent ``name``; ``options`` are its factory's keyword arguments."""
    if name not in _AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {', '.join(available_agents())}")
    return _AGENTS[name](perception=perception, **options)


def steer_toward(bearing_rad: float | np.ndarray, rover: RoverSpec,
                 gain: float = 2.0) -> float | np.ndarray:
    """The straight-to-goal steering law: command in [-1, 1] proportional to the goal's
    bearing (rad, left positive), full lock from ``rover.max_steer_rad / gain`` on."""
    return np.clip(gain * np.asarray(bearing_rad) / rover.max_steer_rad, -1.0, 1.0)


class StraightToGoal:
    """Baseline with no map: steer toward the goal at full speed."""

    def __init__(self, perception: str = "ground_truth", gain: float = 2.0) -> None:
        self.gain = float(gain)
        self.gave_up = False

    def reset(self, env: Any, obs: dict, info: dict) -> None:
        self._goal = np.asarray(env.unwrapped.goal, dtype=np.float64)
        self._rover = env.unwrapped.rover

    def act(self, obs: dict, info: dict) -> np.ndarray:
        pose, _, _ = pose_from_state(obs["state"])
        bearing = math.atan2(self._goal[1] - pose[1], self._goal[0] - pose[0]) - pose[2]
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        return np.array([1.0, steer_toward(bearing, self._rover, self.gain)], np.float32)

    def stats(self) -> dict[str, float]:
        return {"planning_time_s": 0.0, "replans": 0}


def _navigator(planner: str, semantic: bool, **settings: Any) -> AgentFactory:
    def factory(perception: str = "ground_truth", **options: Any) -> Navigator:
        params = replace(NavigatorParams(planner=planner, semantic=semantic, **settings),
                         **options)
        return Navigator(params, perception=perception)

    return factory


#: Entry-point group of agent plugins.
PLUGIN_GROUP = "marstta.agents"


def _plugin(entry: EntryPoint) -> AgentFactory:
    """A factory that imports ``entry``'s module on first use."""

    def factory(**options: Any) -> Agent:
        return entry.load()(**options)

    return factory


register_agent("straight", StraightToGoal)
register_agent("astar_geom", _navigator("astar", semantic=False))
register_agent("astar_gep", _navigator("astar", semantic=True))
register_agent("hybrid_geom", _navigator("hybrid_astar", semantic=False))
register_agent("hybrid_gep", _navigator("hybrid_astar", semantic=True))
register_agent("hybrid_gep_fwd", _navigator("hybrid_astar", semantic=True, reverse=False,
                                            margins=PAPER_MARGINS))
for _entry in entry_points(group=PLUGIN_GROUP):
    if _entry.name not in _AGENTS:
        register_agent(_entry.name, _plugin(_entry))
