"""Benchmark plots: how episodes ended, distributions per agent, paths over the cost map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from marstta.bench.stats import OUTCOMES, aggregate

from .costmaps import cost_colormap

#: The colour of each outcome (:data:`marstta.bench.stats.OUTCOMES`) in plots and on the board.
OUTCOME_COLOURS = {"success": "#1a9641", "entrapped": "#e6b800", "rolled_over": "#d7191c",
                   "no_path": "#fdae61", "timeout": "#7b7b7b", "left_map": "#2c7bb6",
                   "sim_unstable": "#984ea3", "error": "#000000", "worker_died": "#666666"}


def plot_outcomes(rows: list[dict[str, Any]], path: Path) -> Path:
    """Stacked bars: how each agent's episodes ended."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agents = [r["agent"] for r in rows]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(agents) + 2), 4.2), layout="constrained")
    bottom = np.zeros(len(rows))
    for o in OUTCOMES:
        frac = np.array([r[f"n_{o}"] / r["episodes"] for r in rows])
        if frac.any():
            ax.bar(agents, frac, bottom=bottom, color=OUTCOME_COLOURS[o], label=o.replace("_", " "))
            bottom += frac
    ax.set_ylabel("fraction of episodes")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    ax.set_title("How episodes ended")
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_distributions(records: list[dict[str, Any]], path: Path) -> Path:
    """Box plots of time to goal (successes) and distance driven, per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agents = list(dict.fromkeys(r["spec"]["agent"] for r in records))
    fig, axes = plt.subplots(1, 2, figsize=(max(8.0, 1.6 * len(agents) + 4), 4.0),
                             layout="constrained")
    for ax, key, label, only_success in (
        (axes[0], "time_to_goal_s", "time to goal (sim s, successes)", True),
        (axes[1], "path_length_m", "distance driven (m)", False),
    ):
        data = [[r[key] for r in records if r["spec"]["agent"] == a and r.get(key) is not None
                 and (r.get("success") or not only_success)] for a in agents]
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=agents)
        ax.set_ylabel(label)
        plt.setp(ax.get_xticklabels(), rotation=20, ha="right")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_paths(records: list[dict[str, Any]], path: Path) -> Path:
    """Trajectories of the agents of one seed over that episode's TTA-GEP cost map.

    The terrain is rebuilt from the first record's spec (the env is deterministic in
    its seed), so no map needs storing with the results.
    """
    import gymnasium as gym
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from marstta.tta import TTAParams, gep_cost, terrain_features

    spec = records[0]["spec"]
    env = gym.make("MarsTTA-v0", difficulty=spec["difficulty"], **spec["env"])
    try:
        env.reset(seed=spec["seed"])
        terrain = env.unwrapped.terrain.resample(0.1)
    finally:
        env.close()
    params = TTAParams()
    cost = gep_cost(terrain_features(terrain.height, terrain.resolution, params=params),
                    terrain.labels, params)
    ox, oy = terrain.origin
    w, h = terrain.size_m
    fig, ax = plt.subplots(figsize=(7.5, 7), layout="constrained")
    ax.imshow(cost, origin="lower", extent=(ox, ox + w, oy, oy + h), cmap=cost_colormap(),
              vmin=0.0, vmax=float(np.nextafter(np.float32(1), np.float32(0))),
              interpolation="nearest")
    colours = plt.get_cmap("tab10")
    for i, r in enumerate(records):
        xy = np.asarray(r.get("trajectory", []), dtype=float)
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], lw=2.2, color=colours(i % 10),
                    label=f"{r['spec']['agent']}: {r.get('outcome', r.get('status'))}")
    start, goal = records[0].get("start"), records[0].get("goal")
    if start and goal:
        ax.plot(*start, "wo", mec="k", ms=9, label="start")
        ax.plot(*goal, "w*", mec="k", ms=15, label="goal")
        pts = np.array([start, goal] + [p for r in records for p in r.get("trajectory", [])])
        lo, hi = pts.min(axis=0) - 3.0, pts.max(axis=0) + 3.0
        ax.set_xlim(max(ox, lo[0]), min(ox + w, hi[0]))
        ax.set_ylim(max(oy, lo[1]), min(oy + h, hi[1]))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"seed {spec['seed']} ({spec['difficulty']}): paths over the TTA-GEP cost")
    ax.legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_plots(records: list[dict[str, Any]], out_dir: Path) -> list[Path]:
    """``outcomes.png`` and ``distributions.png`` of ``records`` under ``out_dir``; returns
    the paths (none for no records)."""
    rows = aggregate(records)
    if not rows:
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    return [plot_outcomes(rows, out_dir / "outcomes.png"),
            plot_distributions(records, out_dir / "distributions.png")]
