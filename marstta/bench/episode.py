"""One scored episode of an agent in ``MarsTTA-v0``: the unit of the benchmark.

:func:`rollout` drives an agent through an env until the episode ends and returns its
scores; :func:`run_episode` builds both from an :class:`~marstta.bench.EpisodeSpec`
(the function the benchmark runner calls in its workers).

Outcomes: ``success`` (goal reached), ``rolled_over``, ``entrapped``, ``no_path``
(the agent gave up: no plan to the goal), ``timeout`` (the ``TimeLimit``),
``left_map`` and ``sim_unstable``. A navigator's record carries ``replan_events``: why
each replan happened, what came of it and which planner mode answered
(:class:`marstta.nav.navigator.Replan`), so that a failure can be explained from the
record alone; its replay fields (channels, adopted plans, collisions, the terrain's seed,
the perceived map) come from :class:`marstta.bench.trace.EpisodeTrace`.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

from marstta.nav.agents import Agent, make_agent
from marstta.planners import PlannerParams, plan
from marstta.planners.metrics import path_length

from .provenance import config_hash
from .stats import CROSS_TRACK_FIELDS
from .trace import EpisodeTrace

#: Trajectory points are stored every this many control steps.
TRACE_EVERY = 5
#: A step counts as turning in the curvature tracking when its commanded curvature is at
#: least this share of full lock and the rover moves at least ``TRACKING_MIN_STEP_M``.
TURNING_SHARE = 0.25
TRACKING_MIN_STEP_M = 0.01


class CurvatureTracking:
    """Achieved over commanded path curvature on the turning steps of an episode:
    ``sum(dyaw sign(kappa) sign(ds)) / sum(|kappa| |ds|)`` over the steps whose
    command ``kappa`` (``info["curvature_command"]``, 1/m) is at least ``TURNING_SHARE``
    of full lock, ``ds`` the step's travel along the heading (m), ``dyaw`` its turn
    (rad); 1 when the rover turns exactly as told, None with no turning step."""

    def __init__(self, pose: np.ndarray, full_lock_curvature: float) -> None:
        self._pose = np.asarray(pose, dtype=np.float64)
        self._threshold = TURNING_SHARE * full_lock_curvature
        self._achieved = self._commanded = 0.0

    def add(self, pose: np.ndarray, curvature_command: float) -> None:
        """One step: the pose after it ((3,) x, y, yaw) and its commanded curvature."""
        pose = np.asarray(pose, dtype=np.float64)
        yaw = self._pose[2]
        ds = float((pose[0] - self._pose[0]) * np.cos(yaw) + (pose[1] - self._pose[1])
                   * np.sin(yaw))
        if abs(curvature_command) >= self._threshold and abs(ds) >= TRACKING_MIN_STEP_M:
            dyaw = (pose[2] - yaw + np.pi) % (2.0 * np.pi) - np.pi
            self._achieved += dyaw * np.sign(curvature_command) * np.sign(ds)
            self._commanded += abs(curvature_command) * abs(ds)
        self._pose = pose

    @property
    def ratio(self) -> float | None:
        return self._achieved / self._commanded if self._commanded > 0.0 else None


def reference_path(grid: Any, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
    """(N, 3) poses of the shortest path from ``start`` to ``goal`` ((2,) x, y, m) that
    avoids impassable ground of ``grid`` (a GridMap with a ``cost`` layer): classical A*
    with no terrain-cost weight; None when there is none."""
    try:
        result = plan(grid, (start[0], start[1], 0.0), goal, planner="astar",
                      params=PlannerParams(cost_weight=0.0, max_time_s=5.0))
    except ValueError:  # start or goal on ground the analysis forbids
        return None
    return result.poses if result.ok else None


def reference_length(env: Any) -> float:
    """Length (m) of the shortest path from start to goal that avoids impassable ground.

    :func:`reference_path` on the privileged TTA-GEP cost map of the episode: the
    ``l_i`` of SPL. The straight line when no path exists.
    """
    base = env.unwrapped
    start = base.rover_pose()[:2]
    path = reference_path(base.ground_truth.grid, start, base.goal)
    return float(np.hypot(*(base.goal - start))) if path is None else path_length(path)


def rollout(env: Any, agent: Agent, seed: int, options: dict | None = None) -> dict[str, Any]:
    """Run one episode of ``agent`` in ``env`` (a ``gym.make``'d MarsTTA-v0); its scores."""
    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    start = base.rover_pose()[:2]
    goal = np.asarray(base.goal, dtype=np.float64).copy()
    reference = reference_length(env)
    agent.reset(env, obs, info)
    replay = EpisodeTrace(TRACE_EVERY)
    replay.add(0, obs, info, agent)
    max_steps = env.spec.max_episode_steps if env.spec is not None else None
    trace = [start.tolist()]
    rover = base.rover
    tracking = CurvatureTracking(base.rover_pose(), rover.curvature(rover.max_steer_rad))
    slips, sinks = [], []
    max_sink = 0.0
    steps = 0
    outcome = "timeout"
    while True:
        if agent.gave_up:
            outcome = "no_path"
            break
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        steps += 1
        replay.add(steps, obs, info, agent)
        tracking.add(base.rover_pose(), info["curvature_command"])
        slips.append(info["slip"])
        sinks.append(info["sinkage"])
        max_sink = max(max_sink, float(np.max(info["sinkage_per_wheel"])))
        if steps % TRACE_EVERY == 0:
            trace.append(obs["state"][:2].astype(float).tolist())
        if terminated or truncated:
            if info["is_success"]:
                outcome = "success"
            elif info["rolled_over"]:
                outcome = "rolled_over"
            elif info["entrapped"]:
                outcome = "entrapped"
            elif info["sim_unstable"]:
                outcome = "sim_unstable"
            elif max_steps is not None and steps >= max_steps:
                outcome = "timeout"
            else:
                outcome = "left_map"
            break
    trace.append(obs["state"][:2].astype(float).tolist())
    success = outcome == "success"
    stats = agent.stats()
    return {
        "status": "ok",
        "outcome": outcome,
        "success": success,
        "collisions": int(info["collisions"]),
        "rolled_over": outcome == "rolled_over",
        "entrapped": outcome == "entrapped",
        "sim_time_s": float(info["sim_time"]),
        "time_to_goal_s": float(info["sim_time"]) if success else None,
        "path_length_m": float(info["distance_driven"]),
        "reference_length_m": reference,
        "straight_line_m": float(np.hypot(*(goal - start))),
        "final_distance_m": float(info["goal_distance"]),
        "mean_slip": float(np.mean(slips)) if slips else 0.0,
        "mean_sinkage_m": float(np.mean(sinks)) if sinks else 0.0,
        "max_sinkage_m": max_sink,
        "curvature_tracking": tracking.ratio,
        **{key: stats.get("tracking", {}).get(key) for key in CROSS_TRACK_FIELDS},
        "planning_time_s": float(stats.get("planning_time_s", 0.0)),
        "replans": int(stats.get("replans", 0)),
        "replan_events": list(stats.get("events", [])),
        "steps": steps,
        "start": start.tolist(),
        "goal": goal.tolist(),
        "trajectory": trace,
        **replay.fields(base),
    }


def run_episode(spec: Any) -> dict[str, Any]:
    """Score ``spec`` (an :class:`~marstta.bench.EpisodeSpec`): the benchmark's unit of work."""
    t0 = time.perf_counter()
    env = gym.make("MarsTTA-v0", difficulty=spec.difficulty, perception=spec.perception,
                   **spec.env)
    try:
        agent = make_agent(spec.agent, perception=spec.perception, **spec.agent_options)
        result = rollout(env, agent, spec.seed, spec.reset_options())
        result["env_config"] = env.unwrapped.config_dict()
    finally:
        env.close()
    result["config_hash"] = config_hash({"env": result["env_config"], "agent": spec.agent,
                                         "agent_options": spec.agent_options})
    result["wall_time_s"] = time.perf_counter() - t0
    return result
