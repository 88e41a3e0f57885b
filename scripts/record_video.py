"""Record MarsTTA-v0 ``rgb_array`` frames to an mp4 or gif: the rover drives at full
throttle from soil into a soft sand patch and sticks.

    .venv/bin/python scripts/record_video.py docs/sand_entrapment.gif [--seed 0]

The terrain is the easy preset's generator at 16 m with a sand patch stamped on it;
the planned path (a straight line to the goal) is drawn in green.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter

from marstta.core.classes import TerrainClass
from marstta.envs import MarsTTAEnv, Terrain, generate_terrain
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.viz.video import write_video

#: Scenario: terrain side (m), sand patch centre and radius (m), start and goal.
SIZE_M = 16.0
SAND_CENTRE = (10.0, 8.0)
SAND_RADIUS_M = 4.0
START = (3.0, 8.0, 0.0)
GOAL = (14.5, 8.0)
HOLD_FRAMES = 15  # frames kept after the episode ends


def sand_scene(seed: int) -> Terrain:
    """A gentle generated terrain with a smoothed sand patch across the straight route."""
    base = generate_terrain(seed, SIZE_M, 0.05, "easy", rock_k=0.0)
    rows, cols = base.shape
    x = (np.arange(cols) + 0.5) * base.resolution + base.origin[0]
    y = (np.arange(rows) + 0.5) * base.resolution + base.origin[1]
    xx, yy = np.meshgrid(x, y)
    inside = np.hypot(xx - SAND_CENTRE[0], yy - SAND_CENTRE[1]) < SAND_RADIUS_M
    labels = base.labels.copy()
    labels[inside] = TerrainClass.SAND
    level = float(base.height[inside].mean())
    weight = gaussian_filter(inside.astype(float), 6.0)
    height = (1 - weight) * base.height + weight * level  # drift fills the ground level
    route = (np.abs(yy - START[1]) < 1.2) & (xx < SAND_CENTRE[0])
    labels[route & ~inside] = TerrainClass.SOIL  # a clear soil approach
    # every sand patch of this scene is drift sand, so the stamped one traps
    return Terrain(height=height, labels=labels, resolution=base.resolution, seed=seed,
                   metadata={SAND_KINDS_KEY: "drift"})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=400)
    parser.add_argument("--width", type=int, default=400)
    parser.add_argument("--height", type=int, default=300)
    args = parser.parse_args()
    env = MarsTTAEnv(render_mode="rgb_array", render_width=args.width,
                     render_height=args.height)
    path = np.array([START[:2], GOAL])
    obs, info = env.reset(seed=args.seed, options={"terrain": sand_scene(args.seed),
                                                   "start": START, "goal": GOAL, "path": path})
    frames = [env.render()]
    for _ in range(args.max_steps):
        fwd, left, _ = obs["goal"]  # steer toward the goal, full throttle
        steer = float(np.clip(math.atan2(left, fwd) / env.rover.max_steer_rad, -1.0, 1.0))
        obs, _, term, trunc, info = env.step(np.array([1.0, steer], np.float32))
        frames.append(env.render())
        if term or trunc:
            break
    frames += [frames[-1]] * HOLD_FRAMES
    write_video(frames, args.out, env.metadata["render_fps"])
    env.close()
    print(f"{args.out}: {len(frames)} frames; entrapped={info['entrapped']} "
          f"success={info['is_success']} sinkage={info['sinkage'] * 100:.1f} cm "
          f"slip={info['slip']:.2f} distance={info['distance_driven']:.2f} m "
          f"sim_time={info['sim_time']:.1f} s")


if __name__ == "__main__":
    main()
