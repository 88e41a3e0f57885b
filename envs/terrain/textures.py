"""Semantic texture images of terrains, for MuJoCo's heightfield material.

Each class has its own colour and texture statistics (soil yellow-brown and mottled,
sand lighter and streaked by its ripples, bedrock grey plates with dark cracks, rocks
dark with strong shading, ridges redder outcrops banded by their layers, wheel traces
darker compacted soil printed with grouser marks, holes dark pits), and every class
shares a low-frequency dust tint, fine grain and relief shading, with soft class
boundaries, so the colour distributions of neighbouring classes overlap and a
classifier must use texture and context.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.ndimage as ndi

from marstta.core.classes import NUM_CLASSES, TerrainClass
from marstta.core.validation import non_negative, positive, unit_interval

from .generation import smooth_noise
from .terrain import Terrain

#: Largest texture generated (texels), a guard against accidental huge images.
MAX_TEXELS = 64_000_000


def _default_palette() -> tuple[tuple[int, int, int], ...]:
    colours = {
        TerrainClass.SOIL: (158, 104, 66),
        TerrainClass.BEDROCK: (128, 116, 106),
        TerrainClass.ROCK: (74, 58, 50),
        TerrainClass.ROVER: (200, 200, 200),
        TerrainClass.SKY: (190, 160, 130),
        TerrainClass.RIDGE: (150, 78, 62),
        TerrainClass.TRACE: (112, 72, 50),
        TerrainClass.SAND: (190, 146, 98),
        TerrainClass.HOLE: (58, 40, 30),
    }
    return tuple(colours[c] for c in TerrainClass)


def _default_grain() -> tuple[float, ...]:
    grain = {TerrainClass.SOIL: 0.10, TerrainClass.BEDROCK: 0.05, TerrainClass.ROCK: 0.12,
             TerrainClass.ROVER: 0.02, TerrainClass.SKY: 0.02, TerrainClass.RIDGE: 0.06,
             TerrainClass.TRACE: 0.03, TerrainClass.SAND: 0.04, TerrainClass.HOLE: 0.08}
    return tuple(grain[c] for c in TerrainClass)


@dataclass(frozen=True)
class TextureParams:
    """Appearance parameters of :func:`terrain_texture` (relative amplitudes unless noted)."""

    palette: tuple[tuple[int, int, int], ...] = field(default_factory=_default_palette)
    grain: tuple[float, ...] = field(default_factory=_default_grain)  #: per-class speckle
    dust_amplitude: float = 0.12  #: shared low-frequency tint, blurs the classes together
    dust_scale_m: float = 4.0
    mottle_amplitude: float = 0.08  #: mid-scale blotches of soil and ridge
    mottle_scale_m: float = 0.4
    shading: float = 0.9  #: weight of the relief shading (Lambert, sun at sun_*)
    shade_floor: float = 0.35  #: least shading factor (sky light fills the shadows)
    rock_shading: float = 1.6  #: extra shading gain on rocks
    sun_azimuth_deg: float = 315.0
    sun_elevation_deg: float = 35.0
    cavity_gain: float = 15.0  #: darkening per metre below the local mean surface
    cavity_scale_m: float = 0.06  #: scale over which concavity is measured
    ripple_contrast: float = 0.25  #: contrast of the streaks sand ripples draw
    ripple_height_m: float = 0.004  #: ripple relief that gives full streak contrast
    boundary_blur_m: float = 0.03  #: soft class boundaries
    ridge_band_m: float = 0.25  #: height period of the layer bands on ridges
    ridge_band_contrast: float = 0.12
    tread_contrast: float = 0.35  #: contrast of the grouser marks in wheel traces
    tread_height_m: float = 0.002  #: grouser relief that gives full tread contrast
    tread_scale_m: float = 0.05  #: scale of the relief the grouser marks stand out from

    def __post_init__(self) -> None:
        if len(self.palette) != NUM_CLASSES or any(len(c) != 3 for c in self.palette):
            raise ValueError(f"palette needs {NUM_CLASSES} RGB triples")
        if len(self.grain) != NUM_CLASSES:
            raise ValueError(f"grain needs {NUM_CLASSES} entries")
        for g in self.grain:
            non_negative("grain", g)
        for name in ("dust_amplitude", "mottle_amplitude", "shading", "rock_shading",
                     "cavity_gain", "ripple_contrast", "boundary_blur_m",
                     "ridge_band_contrast", "tread_contrast"):
            non_negative(name, getattr(self, name))
        unit_interval("shade_floor", self.shade_floor)
        for name in ("dust_scale_m", "mottle_scale_m", "cavity_scale_m", "ripple_height_m",
                     "ridge_band_m", "tread_height_m", "tread_scale_m"):
            positive(name, getattr(self, name))
        if not 0.0 < self.sun_elevation_deg <= 90.0:
            raise ValueError(f"sun_elevation_deg must be in (0, 90], got {self.sun_elevation_deg}")


def _to_texels(terrain: Terrain, texel: float) -> tuple[np.ndarray, np.ndarray]:
    """Height (bilinear) and labels (nearest) of the terrain at texel centres."""
    nx = max(1, int(round(terrain.size_m[0] / texel)))
    ny = max(1, int(round(terrain.size_m[1] / texel)))
    if nx * ny > MAX_TEXELS:
        raise ValueError(f"texture of {ny} x {nx} texels exceeds the limit of {MAX_TEXELS}")
    # texel centres in the terrain's cell units
    u = (np.arange(nx) + 0.5) * (terrain.shape[1] / nx)
    v = (np.arange(ny) + 0.5) * (terrain.shape[0] / ny)
    rows = np.clip(np.floor(v).astype(np.int64), 0, terrain.shape[0] - 1)
    cols = np.clip(np.floor(u).astype(np.int64), 0, terrain.shape[1] - 1)
    labels = terrain.labels[rows[:, None], cols[None, :]]
    if (nx, ny) == (terrain.shape[1], terrain.shape[0]):
        return terrain.height.astype(np.float64), labels
    vv, uu = np.meshgrid(v - 0.5, u - 0.5, indexing="ij")
    height = ndi.map_coordinates(terrain.height.astype(np.float64), [vv, uu], order=1,
                                 mode="nearest")
    return height, labels


def terrain_texture(terrain: Terrain, texel_size_m: float | None = None,
                    seed: int | None = None,
                    params: TextureParams | None = None) -> np.ndarray:
    """A semantic RGB texture of ``terrain``: uint8 (H, W, 3), row 0 at the lowest y.

    ``texel_size_m`` defaults to the terrain's resolution (one texel per cell; 1-2 cm
    is plenty for the Navcam). ``seed`` (default: the terrain's seed, or 0) drives the
    noise, so the same terrain and seed give the same bytes.
    """
    p = params or TextureParams()
    texel = terrain.resolution if texel_size_m is None else positive("texel_size_m",
                                                                     texel_size_m)
    if seed is None:
        seed = terrain.seed if terrain.seed is not None else 0
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7E47]))
    height, labels = _to_texels(terrain, texel)
    shape = labels.shape

    # per-class base colour and grain, with soft boundaries between classes
    palette = np.asarray(p.palette, dtype=np.float64) / 255.0
    blur = p.boundary_blur_m / texel
    colour = palette[labels]
    grain_amp = np.asarray(p.grain)[labels]
    if blur > 0.3:
        colour = ndi.gaussian_filter(colour, sigma=(blur, blur, 0), mode="nearest")
        grain_amp = ndi.gaussian_filter(grain_amp, sigma=blur, mode="nearest")

    # shared variation: dust tint (also shifts hue a little), mottling, grain
    dust = smooth_noise(rng, shape, texel, p.dust_scale_m)
    mottle = smooth_noise(rng, shape, texel, p.mottle_scale_m)
    grain = rng.standard_normal(shape)
    is_soil = np.isin(labels, (TerrainClass.SOIL, TerrainClass.RIDGE, TerrainClass.TRACE))
    gain = (1.0 + p.dust_amplitude * dust + p.mottle_amplitude * mottle * is_soil
            + grain_amp * grain)
    tint = np.stack([1.0 + 0.04 * dust, np.ones(shape), 1.0 - 0.05 * dust], axis=-1)

    # relief shading: Lambert with a low sun, stronger on rocks
    gy, gx = np.gradient(height, texel)
    az, el = math.radians(p.sun_azimuth_deg), math.radians(p.sun_elevation_deg)
    sun = np.array([math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)])
    lambert = (-gx * sun[0] - gy * sun[1] + sun[2]) / np.sqrt(gx * gx + gy * gy + 1.0)
    relief = lambert / sun[2] - 1.0  # 0 on flat ground
    rock = labels == TerrainClass.ROCK
    shade = np.maximum(1.0 + p.shading * relief * np.where(rock, p.rock_shading, 1.0),
                       p.shade_floor)

    # cavities (cracks, pits, track grooves) darken; sand ripples streak
    sigma = max(p.cavity_scale_m / texel, 0.5)
    local = height - ndi.gaussian_filter(height, sigma=sigma, mode="nearest")
    cavity = np.clip(1.0 + p.cavity_gain * np.minimum(local, 0.0), 0.4, 1.0)
    sand = labels == TerrainClass.SAND
    ripple = 1.0 + sand * p.ripple_contrast * np.tanh(local / p.ripple_height_m)

    # class marks: layer bands on ridges (iso-height strata), grouser prints in traces
    ridge = labels == TerrainClass.RIDGE
    strata = np.tanh(2.5 * np.sin(2.0 * np.pi * height / p.ridge_band_m))  # flat-topped
    bands = 1.0 + ridge * p.ridge_band_contrast * strata
    trace = labels == TerrainClass.TRACE
    tread = 1.0
    if trace.any():  # the high-pass is a full-texture filter: only where traces exist
        fine = height - ndi.gaussian_filter(height, sigma=max(p.tread_scale_m / texel, 0.5),
                                            mode="nearest")
        tread = 1.0 + trace * p.tread_contrast * np.tanh(fine / p.tread_height_m)

    rgb = colour * tint * (gain * shade * cavity * ripple * bands * tread)[..., None]
    return (np.clip(rgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
