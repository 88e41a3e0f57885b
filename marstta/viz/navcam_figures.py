"""Pictures of the Navcam mapping: the paper's Figure 5 and 6 analogs from a built map.

:func:`build_navcam_map` places the rover (kinematically, chassis level at ride
height) at a sequence of poses on a terrain and fuses one Navcam frame per pose;
:func:`write_navcam_figures` does that and writes

* ``navcam_stereo.png``: the left Navcam image beside its SGBM disparity;
* ``navcam_map.png``: Figure 5 analog, top view of the built 2.5D elevation map (a),
  the same fused with the terrain labels (b), and the ground truth classes (c);
* ``navcam_cost.png``: Figure 6 analog from the built map, geometry-only cost (a)
  vs TTA-GEP (b), [0, 1] colour map, red impassable, grey unknown.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from marstta.core.classes import CLASS_COLORS, CLASS_NAMES, UNKNOWN_LABEL, TerrainClass
from marstta.core.rover import RoverSpec
from marstta.envs.navcam import NavcamParams, set_rover_pose
from marstta.envs.navcam_mapper import NavcamMapper, NavcamMapperParams
from marstta.envs.scene import SceneSettings, build_scene
from marstta.envs.terrain import Terrain, terrain_texture
from marstta.tta import TTAParams, gep_cost, terrain_features
from marstta.tta.classifier import TerrainClassifier

from .costmaps import save_cost_comparison
from .terrain_preview import hillshade

#: Texture resolution of the scene (m per texel): fine enough for stereo matching.
TEXEL_M = 0.01
#: Margin (m) around the mapped area in the map pictures.
CROP_MARGIN_M = 0.5


def build_navcam_map(terrain: Terrain, poses: list[tuple[float, float, float]],
                     params: NavcamMapperParams | None = None,
                     rng: np.random.Generator | None = None,
                     labeller: TerrainClassifier | None = None,
                     survey: bool = False) -> NavcamMapper:
    """A mapper that has fused one frame at each pose (x, y, yaw) on ``terrain``, or with
    ``survey`` the mast's survey (:meth:`NavcamMapper.survey`, as the env takes it at
    reset) at each pose, its points labelled by ``labeller`` (None: by
    ``params.oracle_labels``).

    The caller closes the returned mapper; its ``last_frame`` and ``last_cloud`` are
    those of the last pose.
    """
    params = NavcamMapperParams(oracle_labels="pixels") if params is None else params
    side = max(params.navcam.width, params.navcam.height)
    scene = build_scene(terrain, SceneSettings(offscreen_size=max(side, 16)),
                        terrain_texture(terrain, texel_size_m=TEXEL_M))
    data = scene.new_data()
    mapper = NavcamMapper(scene.model, data, scene.physics_terrain, params,
                          np.random.default_rng(0) if rng is None else rng)
    for x, y, yaw in poses:
        ground = float(scene.physics_terrain.height_at(np.array([x, y])))
        set_rover_pose(scene.model, data, np.array([x, y, ground + RoverSpec().ride_height_m]),
                       yaw)
        if survey:
            mapper.survey(labeller)
        else:
            mapper.update(labeller)
    return mapper


def _crop(mask: np.ndarray, margin: int) -> tuple[slice, slice]:
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return slice(0, mask.shape[0]), slice(0, mask.shape[1])
    return (slice(max(rows.min() - margin, 0), min(rows.max() + 1 + margin, mask.shape[0])),
            slice(max(cols.min() - margin, 0), min(cols.max() + 1 + margin, mask.shape[1])))


def _map_rgb(elevation: np.ndarray, labels: np.ndarray | None, resolution: float) -> np.ndarray:
    """RGBA (rows, cols, 4): hillshaded height tint, optionally fused with class colours;
    unknown cells transparent."""
    import matplotlib.pyplot as plt

    known = np.isfinite(elevation)
    z = np.where(known, elevation, np.nanmedian(elevation) if known.any() else 0.0)
    shade = hillshade(z, resolution, exaggeration=2.0)[..., None]
    lo, hi = (np.percentile(z[known], [1, 99]) if known.any() else (0.0, 1.0))
    tint = plt.get_cmap("terrain")(np.clip((z - lo) / max(hi - lo, 1e-6), 0, 1) * 0.8 + 0.1)
    rgb = tint[..., :3] * (0.35 + 0.65 * shade)
    if labels is not None:
        lab = labels.astype(np.int64)
        has = known & (lab != UNKNOWN_LABEL)
        colours = CLASS_COLORS[np.where(has, lab, 0)].astype(np.float64) / 255.0
        rgb = np.where(has[..., None], colours * (0.4 + 0.6 * shade), rgb)
    return np.concatenate([rgb, known[..., None].astype(np.float64)], axis=-1)


def save_map_figure(mapper: NavcamMapper, path: Path,
                    poses: list[tuple[float, float, float]],
                    label_source: str = "ground-truth labels") -> Path:
    """Figure 5 analog of the mapper's map (cropped to the mapped area) and the truth;
    ``label_source`` names where the map's labels came from."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    g = mapper.grid
    rows, cols = _crop(np.isfinite(g["elevation"]), int(CROP_MARGIN_M / g.resolution))
    elev, lab = g["elevation"][rows, cols], g["label"][rows, cols]
    truth = mapper.terrain
    ox, oy = g.origin
    extent = (ox + cols.start * g.resolution, ox + cols.stop * g.resolution,
              oy + rows.start * g.resolution, oy + rows.stop * g.resolution)
    t_rows = slice(int((extent[2] - truth.origin[1]) / truth.resolution),
                   int(math.ceil((extent[3] - truth.origin[1]) / truth.resolution)))
    t_cols = slice(int((extent[0] - truth.origin[0]) / truth.resolution),
                   int(math.ceil((extent[1] - truth.origin[0]) / truth.resolution)))
    fig, axes = plt.subplots(1, 3, figsize=(17, 6), constrained_layout=True)
    measured = float(np.mean(g["count"] > 0))
    panels = (
        (_map_rgb(elev, None, g.resolution), "(a) 2.5D elevation map from the Navcam"),
        (_map_rgb(elev, lab, g.resolution), f"(b) fused with the {label_source}"),
        (_map_rgb(truth.height[t_rows, t_cols].astype(np.float64),
                  truth.labels[t_rows, t_cols], truth.resolution), "(c) ground truth classes"),
    )
    for ax, (img, name) in zip(axes, panels, strict=True):
        ax.set_facecolor("0.5")
        ax.imshow(img, origin="lower", extent=extent, interpolation="nearest")
        xs, ys = [p[0] for p in poses], [p[1] for p in poses]
        ax.plot(xs, ys, "w^", markersize=7, markeredgecolor="k")
        ax.set_title(name)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    present = np.unique(lab[np.isfinite(elev)]).astype(int)
    handles = [Patch(facecolor=CLASS_COLORS[c] / 255.0, edgecolor="0.3", label=CLASS_NAMES[c])
               for c in TerrainClass if c in present]
    axes[2].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                   frameon=False, title="class")
    fig.suptitle(f"Navcam map at {g.resolution * 100:.0f} cm, {len(poses)} frames "
                 f"(triangles: rover positions); grey: unknown; measured cells "
                 f"{measured:.1%} of the map, the rest IDW-filled or unknown")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def save_stereo_figure(mapper: NavcamMapper, path: Path) -> Path:
    """The last left Navcam image beside its disparity (invalid pixels grey)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frame, cloud = mapper.last_frame, mapper.last_cloud
    if frame is None or cloud is None:
        raise ValueError("the mapper has no frame yet; call update() first")
    f = cloud.downsample
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.2), constrained_layout=True)
    axes[0].imshow(frame.left)
    axes[0].set_title(f"left Navcam image ({frame.left.shape[1]} x {frame.left.shape[0]})")
    cmap = plt.get_cmap("turbo").with_extremes(bad="0.5")
    im = axes[1].imshow(cloud.disparity * f, cmap=cmap, interpolation="nearest",
                        extent=(-0.5, frame.left.shape[1] - 0.5, frame.left.shape[0] - 0.5,
                                -0.5))
    valid = float(np.isfinite(cloud.disparity).mean())
    axes[1].set_title(f"SGBM disparity at 1/{f} resolution ({valid:.0%} valid; grey: none)")
    fig.colorbar(im, ax=axes[1], shrink=0.8).set_label("disparity (full-resolution pixels)")
    for ax in axes:
        ax.set_axis_off()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def save_cost_figure(mapper: NavcamMapper, path: Path) -> Path:
    """Figure 6 analog: geometry-only vs TTA-GEP cost of the built map (cropped)."""

    g = mapper.grid
    params = TTAParams()
    window = params.window_cells(g.resolution)
    feats = terrain_features(g["elevation"], g.resolution, params=params)
    labels = g["label"]
    known = np.isfinite(g["elevation"])
    geometry = np.where(known, gep_cost(feats, None, params), np.nan)
    gep = np.where(known, gep_cost(feats, labels, params), np.nan)
    rows, cols = _crop(known, int(CROP_MARGIN_M / g.resolution))
    title = (f"Costs of the Navcam map ({g.resolution * 100:.0f} cm cells, plane-fit window "
             f"{window} cells, Table 3 thresholds); grey: unknown")
    return save_cost_comparison(geometry[rows, cols], gep[rows, cols], g.resolution, path,
                                title)


def write_navcam_figures(out_dir: str | Path, terrain: Terrain,
                         poses: list[tuple[float, float, float]] | None = None,
                         size: int = 1024, prefix: str = "navcam_",
                         labeller: TerrainClassifier | None = None) -> list[Path]:
    """Map ``terrain`` from the Navcam at ``poses`` (default: the mast's survey at the
    centre, as the env takes it at reset) with ``size`` x ``size`` images, labelled by
    ``labeller`` (the terrain classifier; None: the ground truth of every pixel); write
    the three pictures."""
    out = Path(out_dir)
    survey = poses is None
    if survey:
        x0, y0 = terrain.origin
        poses = [(x0 + terrain.size_m[0] / 2.0, y0 + terrain.size_m[1] / 2.0, 0.0)]
    params = NavcamMapperParams(navcam=NavcamParams(size, size),
                                oracle_labels="pixels" if labeller is None else None)
    mapper = build_navcam_map(terrain, poses, params, labeller=labeller, survey=survey)
    source = "ground-truth labels" if labeller is None else "learned classifier's labels"
    try:
        return [save_stereo_figure(mapper, out / f"{prefix}stereo.png"),
                save_map_figure(mapper, out / f"{prefix}map.png", poses, source),
                save_cost_figure(mapper, out / f"{prefix}cost.png")]
    finally:
        mapper.close()
