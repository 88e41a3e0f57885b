"""The Navcam segmentation data set: left images with per-pixel class masks.

For each of ``n_terrains`` seeded procedural terrains (difficulty presets in turn, with
denser rare features: ridges, wheel traces, sampling holes; a ``smooth_sand_fraction``
share of them lays its sand as flat sheets without dunes or ripples, so that colour and
grain, not the ripple streaks, must tell sand from bedrock) :func:`render_terrain` draws
one sun (azimuth, elevation, brightness; the texture's baked relief shading uses the
same sun), then ``n_images`` rover poses, half of them aimed at a cell of a class drawn
uniformly among the terrain classes present (so rare classes are seen), the rest random;
each left Navcam image gets a Koschmieder dust haze from the rendered depth
(``I t + A (1 - t)``, ``t = exp(-range / visibility)``), an exposure gain and sensor
noise. Masks come from :func:`marstta.envs.navcam_labels.pixel_labels` (255 where no
class is defined: ignored by training and scoring).

Terrains are split by seed (:func:`split_of`): terrain ``i`` goes to ``test`` when
``i % 10 == 0``, ``val`` when ``i % 10 == 1``, else ``train``, so no terrain is in two
splits. :func:`make_dataset` writes one compressed shard per terrain,
``<split>_<seed>.npz`` with ``images`` uint8 (N, H, W, 3), ``labels`` uint8 (N, H, W)
and the draws (``poses`` (N, 6) x, y, z, yaw, pitch, roll; ``haze_m``, ``exposure``
(N,); ``sun`` (3,) azimuth_deg, elevation_deg, diffuse; ``smooth_sand`` bool). Existing
shards are kept, so an interrupted run resumes; ``dataset.json`` records the settings,
and a run with other settings than the folder's (the number of terrains aside) is
refused. ``scripts/make_navcam_dataset.py`` is its command line.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from marstta.core.classes import TerrainClass
from marstta.core.rover import RoverSpec
from marstta.core.validation import integer_at_least, positive, unit_interval

from .navcam import NavcamParams, NavcamRenderer, set_rover_pose
from .navcam_labels import pixel_labels
from .scene import SceneSettings, build_scene
from .terrain import Terrain, TextureParams, generate_terrain, terrain_texture

#: Difficulty presets (keys of :data:`marstta.envs.DIFFICULTIES`) used in turn.
DIFFICULTY_ORDER = ("medium", "hard", "easy", "sand_field")
#: Ground classes a targeted pose may aim at.
TARGET_CLASSES = (TerrainClass.BEDROCK, TerrainClass.ROCK, TerrainClass.RIDGE,
                  TerrainClass.TRACE, TerrainClass.SAND, TerrainClass.HOLE)
#: Split of terrain index i: test when i % SPLIT_PERIOD == 0, val when == 1.
SPLIT_PERIOD = 10
#: Default seed of terrain 0.
FIRST_SEED = 60_000


class DatasetFolderError(ValueError):
    """A data set folder made with other settings, or with a corrupt ``dataset.json``."""


@dataclass(frozen=True)
class DatasetParams:
    """Draws of the data set (ranges are (min, max), sampled uniformly).

    Terrains: ``image_px`` image side (pixels), ``terrain_size_m`` side,
    ``resolutions_m`` (terrain cell, texel) pairs (m) chosen in turn (the env's
    5 cm / 2 cm and the figures' 2 cm / 1 cm), rare-feature densities per 1000 m**2,
    ``smooth_sand_fraction`` share of terrains whose sand has no dunes or ripples (drawn
    from a stream of its own, so the other draws of a terrain do not depend on it).
    Poses: ``edge_margin_m`` keep-out from the map edge, ``targeted_fraction`` of poses
    aimed at a class at ``target_distance_m`` with ``yaw_jitter_deg``, ``tilt_deg``
    largest pitch and roll. Appearance: sun ``sun_elevation_deg`` (azimuth uniform),
    ``sun_diffuse`` light gain, ``ambient`` headlight ambient gain, ``visibility_m``
    haze visibility, ``haze_rgb`` dust colour (0-1), ``exposure`` gain, ``noise_dn``
    sensor noise standard deviation in digital numbers.
    """

    image_px: int = 256
    terrain_size_m: float = 24.0
    resolutions_m: tuple[tuple[float, float], ...] = ((0.05, 0.02), (0.02, 0.01))
    ridge_density: tuple[float, float] = (0.0, 3.0)
    trace_density: tuple[float, float] = (1.0, 4.0)
    hole_density: tuple[float, float] = (10.0, 40.0)
    smooth_sand_fraction: float = 0.3
    edge_margin_m: float = 3.0
    targeted_fraction: float = 0.5
    target_distance_m: tuple[float, float] = (1.5, 6.0)
    yaw_jitter_deg: float = 25.0
    tilt_deg: float = 5.0
    sun_elevation_deg: tuple[float, float] = (15.0, 80.0)
    sun_diffuse: tuple[float, float] = (0.6, 1.1)
    ambient: tuple[float, float] = (0.2, 0.45)
    visibility_m: tuple[float, float] = (15.0, 300.0)
    haze_rgb: tuple[float, float, float] = (0.80, 0.62, 0.45)
    exposure: tuple[float, float] = (0.75, 1.3)
    noise_dn: tuple[float, float] = (0.5, 3.0)

    def __post_init__(self) -> None:
        integer_at_least("image_px", self.image_px, 16)
        positive("terrain_size_m", self.terrain_size_m)
        positive("edge_margin_m", self.edge_margin_m)
        unit_interval("targeted_fraction", self.targeted_fraction)
        unit_interval("smooth_sand_fraction", self.smooth_sand_fraction)
        if 2.0 * self.edge_margin_m >= self.terrain_size_m:
            raise ValueError("edge_margin_m leaves no room for the rover on the terrain")
        for name in ("ridge_density", "trace_density", "hole_density", "target_distance_m",
                     "sun_elevation_deg", "sun_diffuse", "ambient", "visibility_m",
                     "exposure", "noise_dn"):
            lo, hi = getattr(self, name)
            if not 0.0 <= lo <= hi:
                raise ValueError(f"{name} must be a range 0 <= min <= max, got {(lo, hi)}")
        if not (0.0 < self.sun_elevation_deg[0] and self.sun_elevation_deg[1] <= 90.0):
            raise ValueError(f"sun_elevation_deg must lie in (0, 90], got "
                             f"{self.sun_elevation_deg}")
        if self.visibility_m[0] <= 0.0:
            raise ValueError(f"visibility_m must be > 0, got {self.visibility_m}")


def split_of(index: int) -> str:
    """The split of terrain ``index``: ``test``, ``val`` or ``train``."""
    k = index % SPLIT_PERIOD
    return "test" if k == 0 else "val" if k == 1 else "train"


def _uniform(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def has_smooth_sand(seed: int, p: DatasetParams) -> bool:
    """Whether terrain ``seed`` lays its sand without dunes or ripples (own stream)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5A5D]))
    return bool(rng.random() < p.smooth_sand_fraction)


def make_terrain(index: int, seed: int, p: DatasetParams,
                 rng: np.random.Generator) -> tuple[Terrain, float]:
    """Terrain ``index`` (seed ``seed``) and its texel size (m)."""
    res, texel = p.resolutions_m[index % len(p.resolutions_m)]
    flat_sand = {"dune_amplitude_m": 0.0, "ripple_amplitude_m": 0.0} \
        if has_smooth_sand(seed, p) else {}
    terrain = generate_terrain(seed, p.terrain_size_m, res,
                               DIFFICULTY_ORDER[index % len(DIFFICULTY_ORDER)],
                               ridge_density=_uniform(rng, p.ridge_density),
                               trace_density=_uniform(rng, p.trace_density),
                               hole_density=_uniform(rng, p.hole_density), **flat_sand)
    return terrain, texel


def sample_pose(terrain: Terrain, p: DatasetParams,
                rng: np.random.Generator) -> tuple[float, float, float]:
    """Rover (x, y, yaw) in m, m, rad: aimed at a cell of a present class, or random."""
    x0, y0 = terrain.origin
    sx, sy = terrain.size_m
    lo = np.array([x0 + p.edge_margin_m, y0 + p.edge_margin_m])
    hi = np.array([x0 + sx - p.edge_margin_m, y0 + sy - p.edge_margin_m])
    present = [c for c in TARGET_CLASSES if np.any(terrain.labels == c)]
    if present and rng.random() < p.targeted_fraction:
        cells = np.flatnonzero(terrain.labels == present[rng.integers(len(present))])
        r, c = np.unravel_index(cells[rng.integers(cells.size)], terrain.shape)
        target = np.array([x0 + (c + 0.5) * terrain.resolution,
                           y0 + (r + 0.5) * terrain.resolution])
        away = rng.uniform(0.0, 2.0 * math.pi)
        pos = np.clip(target + _uniform(rng, p.target_distance_m)
                      * np.array([math.cos(away), math.sin(away)]), lo, hi)
        d = target - pos
        yaw = math.atan2(d[1], d[0]) + math.radians(rng.uniform(-1, 1) * p.yaw_jitter_deg)
        return float(pos[0]), float(pos[1]), yaw
    pos = rng.uniform(lo, hi)
    return float(pos[0]), float(pos[1]), float(rng.uniform(0.0, 2.0 * math.pi))


def sun_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit direction (3,) the sunlight travels (world frame), azimuth from +y towards
    +x, the convention of :class:`~marstta.envs.terrain.textures.TextureParams`."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return -np.array([math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)])


def photometry(rgb: np.ndarray, range_m: np.ndarray, visibility_m: float, exposure: float,
               noise_dn: float, haze_rgb: tuple[float, float, float],
               rng: np.random.Generator) -> np.ndarray:
    """Haze, exposure and noise on a uint8 (H, W, 3) image; ``range_m`` (H, W) distance
    from the camera (m). Returns uint8 (H, W, 3)."""
    t = np.exp(-range_m / visibility_m)[..., None]
    img = rgb.astype(np.float64) / 255.0 * t + np.asarray(haze_rgb) * (1.0 - t)
    img = img * exposure * 255.0 + rng.normal(0.0, noise_dn, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


def render_terrain(index: int, seed: int, p: DatasetParams, n_images: int) -> dict:
    """The shard of terrain ``index``: images, labels and the draws (module docstring)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5E6]))
    terrain, texel = make_terrain(index, seed, p, rng)
    azimuth = float(rng.uniform(0.0, 360.0))
    elevation = _uniform(rng, p.sun_elevation_deg)
    diffuse = _uniform(rng, p.sun_diffuse)
    tex = terrain_texture(terrain, texel_size_m=texel, params=replace(
        TextureParams(), sun_azimuth_deg=azimuth, sun_elevation_deg=elevation))
    scene = build_scene(terrain, SceneSettings(offscreen_size=p.image_px), tex)
    model = scene.model
    model.light_dir[0] = sun_direction(azimuth, elevation)
    model.light_diffuse[0] = diffuse * np.array([1.0, 0.9, 0.8])
    data = scene.new_data()
    images = np.empty((n_images, p.image_px, p.image_px, 3), np.uint8)
    labels = np.empty((n_images, p.image_px, p.image_px), np.uint8)
    poses = np.empty((n_images, 6))
    haze = np.empty(n_images)
    exposure = np.empty(n_images)
    with NavcamRenderer(model, NavcamParams(p.image_px, p.image_px)) as cam:
        norms = np.linalg.norm(cam.rig.rays(), axis=-1)
        for k in range(n_images):
            x, y, yaw = sample_pose(terrain, p, rng)
            pitch, roll = np.radians(rng.uniform(-1, 1, 2) * p.tilt_deg)
            z = float(scene.physics_terrain.height_at(np.array([x, y]))) + RoverSpec().ride_height_m
            model.vis.headlight.ambient[:] = _uniform(rng, p.ambient) * np.array([1.0, 0.86, 0.8])
            set_rover_pose(model, data, np.array([x, y, z]), yaw, pitch, roll)
            frame = cam.render(data, depth=True, segmentation=True)
            labels[k] = pixel_labels(frame, cam, scene.physics_terrain, scene.hfield_geom)
            haze[k] = math.exp(rng.uniform(*np.log(p.visibility_m)))
            exposure[k] = _uniform(rng, p.exposure)
            images[k] = photometry(frame.left, frame.depth * norms, haze[k], exposure[k],
                                   _uniform(rng, p.noise_dn), p.haze_rgb, rng)
            poses[k] = (x, y, z, yaw, pitch, roll)
    return {"images": images, "labels": labels, "poses": poses, "haze_m": haze,
            "exposure": exposure, "sun": np.array([azimuth, elevation, diffuse]),
            "seed": np.array(seed), "resolution_m": np.array(terrain.resolution),
            "smooth_sand": np.array(has_smooth_sand(seed, p))}


def write_shard(job: tuple[int, int, Path, DatasetParams, int]) -> Path:
    """Render terrain ``index`` (seed ``seed``) of ``job = (index, seed, path, params,
    n_images)`` and store its shard at ``path`` atomically (through a temporary file)."""
    index, seed, path, p, n_images = job
    shard = render_terrain(index, seed, p, n_images)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **shard)
    tmp.replace(path)
    return path


def record_settings(out: Path, settings: dict) -> None:
    """Write ``out/dataset.json``; :class:`DatasetFolderError` when the folder was made
    with other settings (the number of terrains may grow) or its record is corrupt."""
    path = out / "dataset.json"
    if path.is_file():
        try:
            old = json.loads(path.read_text())
            old["terrains"] = int(old["terrains"])
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as exc:
            raise DatasetFolderError(
                f"{path} is corrupt ({type(exc).__name__}: {exc}); remove it only if the "
                "shards beside it were made with these settings") from None
        differ = sorted(k for k in settings.keys() | old.keys()
                        if k != "terrains" and old.get(k) != settings.get(k))
        if differ:
            raise DatasetFolderError(f"{out} was made with other settings ({', '.join(differ)}: "
                                     f"{[old.get(k) for k in differ]}); use a new folder")
        settings = {**settings, "terrains": max(settings["terrains"], old["terrains"])}
    path.write_text(json.dumps(settings, indent=1) + "\n")


def make_dataset(out: str | Path, p: DatasetParams, n_terrains: int, n_images: int,
                 seed: int = FIRST_SEED, workers: int = 1, progress: bool = True) -> list[Path]:
    """Render the shards of terrains ``0 .. n_terrains - 1`` (seeds ``seed + i``) with
    ``n_images`` images each into ``out``, ``workers`` terrains at once, keeping the
    shards already there. ``dataset.json`` records the counts, ``seed`` and the
    command-line fields of ``p`` (``image_px``, ``terrain_size_m``,
    ``smooth_sand_fraction``); :class:`DatasetFolderError` (before any rendering) when
    ``out`` holds a data set with other ones. Returns the paths of all the shards."""
    for name, value in (("n_terrains", n_terrains), ("n_images", n_images),
                        ("workers", workers)):
        integer_at_least(name, value)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    record_settings(out, {"terrains": n_terrains, "images": n_images, "size": p.image_px,
                          "terrain_size_m": p.terrain_size_m, "seed": seed,
                          "smooth_sand": p.smooth_sand_fraction})
    jobs = [(i, seed + i, out / f"{split_of(i)}_{seed + i}.npz", p, n_images)
            for i in range(n_terrains)]
    todo = [job for job in jobs if not job[2].exists()]
    pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) \
        if workers > 1 else None
    try:
        shards = pool.map(write_shard, todo) if pool else map(write_shard, todo)
        for _ in tqdm(shards, total=len(todo), desc="terrains", unit="terrain",
                      disable=not progress):
            pass
    finally:
        if pool:
            pool.shutdown(cancel_futures=True)
    return [job[2] for job in jobs]
