"""The ``make demo`` job: the paper's method driving a rover on simulated Mars.

Writes into the output folder:

* ``terrain.png``: hillshaded relief with the terrain classes (the terrain preview);
* ``costmap.png``: the paper's Figure 6 analog, geometry-only cost (a) next to the
  TTA-GEP cost with semantic labels (b), [0, 1] colour map, red = impassable;
* ``navcam_stereo.png``, ``navcam_map.png``, ``navcam_cost.png``: a Navcam image
  beside its disparity, the map built from Navcam frames and labelled by the terrain
  classifier (Figure 5 analog) and its geometry-only vs GEP cost (Figure 6 analog);
* ``episode.mp4``: one episode of hybrid A* on the TTA-GEP cost with Navcam
  perception on the medium preset, the map labelled by the terrain classifier: the
  chase camera with the planned path, and an inset of the map the rover builds, with
  its track.

The classifier is the shipped network (``classifier="learned"``) unless told otherwise
(``"oracle"``: ground-truth labels, ``"none"``: geometry only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from marstta.envs import generate_terrain
from marstta.tta import TTAParams, gep_cost, make_classifier, terrain_features
from marstta.viz.costmaps import save_cost_comparison
from marstta.viz.terrain_preview import save_preview

#: Size of the demo terrain: a 20 m square at the paper's 0.02 m (1000 x 1000 cells).
DEMO_SIZE_M = 20.0
DEMO_RESOLUTION_M = 0.02
#: The video's map inset shows this far (m) around the rover.
INSET_HALF_M = 8.0


def record_episode(path: Path, seed: int, preset: str = "medium",
                   agent: str = "hybrid_gep", frame_every: int = 2,
                   classifier: str = "learned") -> tuple[Path, dict]:
    """Drive ``agent`` with Navcam perception, the map labelled by ``classifier`` (a
    mode of :data:`marstta.tta.CLASSIFIER_MODES`), on a preset terrain and film it.

    Returns the video's path and the episode's outcome (``info`` of the last step).
    """
    import gymnasium as gym

    from marstta.assets import terrain_preset
    from marstta.nav.agents import make_agent
    from marstta.viz.video import add_inset, cost_image, draw_track, write_video

    env = gym.make("MarsTTA-v0", perception="navcam", classifier=classifier,
                   render_mode="rgb_array", render_width=640, render_height=480)
    try:
        obs, info = env.reset(seed=seed, options={"terrain": str(terrain_preset(preset))})
        base = env.unwrapped
        nav = make_agent(agent, perception="navcam")
        nav.reset(env, obs, info)
        track = [obs["state"][:2].copy()]
        frames = []
        step = 0
        while True:
            if step % frame_every == 0:
                seen = base.perception.grid
                # the map within INSET_HALF_M of the rover
                n = int(INSET_HALF_M / seen.resolution)
                r, c = (int(v) for v in seen.world_to_cell(track[-1]))
                rs, cs = slice(max(0, r - n), r + n), slice(max(0, c - n), c + n)
                corner = (seen.origin[0] + cs.start * seen.resolution,
                          seen.origin[1] + rs.start * seen.resolution)
                inset = cost_image(seen["cost"][rs, cs], np.isfinite(seen["elevation"][rs, cs]))
                if nav.path is not None:
                    draw_track(inset, nav.path[:, :2], corner, seen.resolution, (0, 90, 255))
                draw_track(inset, np.array(track), corner, seen.resolution, (255, 255, 255))
                frames.append(add_inset(env.render(), inset, side=200))
            if nav.gave_up:
                break
            obs, _, terminated, truncated, info = env.step(nav.act(obs, info))
            track.append(obs["state"][:2].copy())
            step += 1
            if terminated or truncated:
                break
        frames += [frames[-1]] * 10  # hold the last frame
        fps = max(1, round(base.metadata["render_fps"] / frame_every))
        return write_video(frames, path, fps), info
    finally:
        env.close()


def run_demo(out_dir: str | Path, seed: int = 3, classifier: str = "learned") -> list[Path]:
    """Generate the demo terrain, analyse it, drive an episode with the Navcam map
    labelled by ``classifier`` and write the pictures and the video; returns their
    paths."""
    from marstta.assets import terrain_preset
    from marstta.envs import Terrain
    from marstta.viz.navcam_figures import write_navcam_figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    terrain = generate_terrain(seed, size_m=DEMO_SIZE_M, resolution=DEMO_RESOLUTION_M,
                               difficulty="medium")
    params = TTAParams()
    features = terrain_features(terrain.height, terrain.resolution, params=params)
    geometry = gep_cost(features, None, params)
    gep = gep_cost(features, terrain.labels, params)
    title = (f"Terrain seed {seed} ({DEMO_SIZE_M:.0f} m at {DEMO_RESOLUTION_M} m), "
             f"plane-fit window {params.window_m} m, Table 3 thresholds")
    paths = [
        save_preview(terrain, out / "terrain.png"),
        save_cost_comparison(geometry, gep, terrain.resolution, out / "costmap.png", title),
    ]
    labeller = make_classifier(classifier)  # None for oracle and none: true labels
    paths += write_navcam_figures(out, Terrain.load(terrain_preset("medium")), size=512,
                                  labeller=labeller)
    video, info = record_episode(out / "episode.mp4", seed, classifier=classifier)
    outcome = ("reached the goal" if info["is_success"] else
               "was entrapped" if info["entrapped"] else
               "rolled over" if info["rolled_over"] else "did not reach the goal")
    print(f"episode: the rover {outcome} after {info['distance_driven']:.1f} m and "
          f"{info['sim_time']:.0f} s of simulated time, {info['collisions']} collisions")
    return paths + [video]
