"""PNG previews of terrains: hillshaded relief under a translucent class overlay, a legend
with each class's share of the map, a height colour bar and a scale in metres."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from marstta.core.classes import CLASS_COLORS, CLASS_NAMES, TerrainClass
from marstta.envs.terrain import Terrain

#: Hypsometric tint from the lowest to the highest ground (RGB in [0, 1]).
_LOW, _HIGH = np.array([0.42, 0.25, 0.16]), np.array([0.95, 0.80, 0.62])
#: Longest side (pixels) of the map image drawn; larger maps are averaged down.
_MAX_MAP_PIXELS = 1400


@dataclass(frozen=True)
class PreviewParams:
    """Look of :func:`save_preview`."""

    sun_azimuth_deg: float = 315.0  #: light from the north-west, as cartographers do
    sun_elevation_deg: float = 40.0
    vertical_exaggeration: float = 2.0
    overlay_alpha: float = 0.45  #: opacity of the class colours (soil is left clear)
    dpi: int = 130


def hillshade(height: np.ndarray, resolution: float, azimuth_deg: float = 315.0,
              elevation_deg: float = 40.0, exaggeration: float = 1.0) -> np.ndarray:
    """Lambertian hillshade in [0, 1] of a height grid (rows along +y), float32 (rows, cols)."""
    gy, gx = np.gradient(np.asarray(height, dtype=np.float64) * exaggeration, resolution)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    sx, sy, sz = math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)
    shade = (-gx * sx - gy * sy + sz) / np.sqrt(gx * gx + gy * gy + 1.0)
    return np.clip(shade, 0.0, 1.0).astype(np.float32)


def preview_image(terrain: Terrain, params: PreviewParams | None = None) -> np.ndarray:
    """RGB float image (rows, cols, 3) in [0, 1], row 0 at the lowest y: relief + classes."""
    p = params or PreviewParams()
    t = terrain
    factor = max(1, int(math.ceil(max(t.shape) / _MAX_MAP_PIXELS)))
    if factor > 1:
        t = t.resample(t.resolution * factor)
    shade = hillshade(t.height, t.resolution, p.sun_azimuth_deg, p.sun_elevation_deg,
                      p.vertical_exaggeration)
    h = t.height.astype(np.float64)
    level = ((h - h.min()) / max(float(np.ptp(h)), 1e-6))[..., None]
    rgb = (0.3 + 0.7 * shade[..., None]) * (_LOW + level * (_HIGH - _LOW))
    colours = CLASS_COLORS.astype(np.float64) / 255.0
    alpha = np.where(t.labels == TerrainClass.SOIL, 0.0, p.overlay_alpha)[..., None]
    overlay = colours[t.labels] * (0.55 + 0.45 * shade[..., None])
    return np.clip((1 - alpha) * rgb + alpha * overlay, 0.0, 1.0)


def save_preview(terrain: Terrain, path: str | Path, title: str | None = None,
                 params: PreviewParams | None = None) -> Path:
    """Write a PNG preview of ``terrain`` to ``path`` and return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    p = params or PreviewParams()
    path = Path(path)
    img = preview_image(terrain, p)
    x0, y0 = terrain.origin
    extent = (x0, x0 + terrain.size_m[0], y0, y0 + terrain.size_m[1])
    fig, ax = plt.subplots(figsize=(9.0, 8.0), dpi=p.dpi)
    ax.imshow(img, origin="lower", extent=extent, interpolation="antialiased")
    fractions = terrain.class_fractions()
    handles = [Patch(facecolor=CLASS_COLORS[c] / 255.0, edgecolor="0.3",
                     label=f"{CLASS_NAMES[c]}  {100 * fractions[CLASS_NAMES[c]]:.1f}%")
               for c in TerrainClass if fractions[CLASS_NAMES[c]] > 0]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False,
              title="terrain class", fontsize=9)
    ramp = matplotlib.colors.LinearSegmentedColormap.from_list("relief", [_LOW, _HIGH])
    sm = plt.cm.ScalarMappable(cmap=ramp,
                               norm=plt.Normalize(float(terrain.height.min()),
                                                  float(terrain.height.max())))
    cbar = fig.colorbar(sm, ax=ax, fraction=0.04, pad=0.09, location="bottom", shrink=0.6)
    cbar.set_label("height (m)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is None:
        difficulty = terrain.params.get("difficulty", "custom")
        title = (f"MarsTTA terrain: {difficulty}, seed {terrain.seed}, "
                 f"{terrain.size_m[0]:.0f} x {terrain.size_m[1]:.0f} m at "
                 f"{100 * terrain.resolution:.0f} cm")
    ax.set_title(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
