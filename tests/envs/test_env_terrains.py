"""Hand-made terrains for the environment tests (12 x 12 m at 0.05 m unless said),
imported by the other test_env modules, and checks of those terrains."""

from __future__ import annotations

import numpy as np
import pytest

from marstta.core.classes import TerrainClass
from marstta.envs.soils import SAND_KINDS_KEY
from marstta.envs.terrain import Terrain

RES = 0.05


def grid(size_m: float = 12.0, res: float = RES) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre coordinates (x, y), each (n, n), of a square terrain."""
    c = (np.arange(int(round(size_m / res))) + 0.5) * res
    return np.meshgrid(c, c)  # x varies along columns, y along rows


def flat(size_m: float = 12.0, strip: tuple[float, float] | None = None,
         strip_class: int = TerrainClass.SAND, sand_kind: str = "drift",
         ground_class: int = TerrainClass.SOIL, slope_deg: float = 0.0) -> Terrain:
    """Flat ``ground_class`` (tilted up along +x by ``slope_deg``); ``strip`` (x0, x1)
    metres across the whole width gets ``strip_class``, sand of ``sand_kind``."""
    x, _ = grid(size_m)
    labels = np.full(x.shape, ground_class, np.uint8)
    if strip is not None:
        labels[(x >= strip[0]) & (x < strip[1])] = strip_class
    return Terrain(height=x * np.tan(np.radians(slope_deg)), labels=labels, resolution=RES,
                   metadata={SAND_KINDS_KEY: sand_kind})


def twisted_slope(max_slope_deg: float, size_m: float = 12.0) -> Terrain:
    """Flat up to x = 3 m, then a side slope (tilt about the x axis) growing to
    ``max_slope_deg`` at x = 6 m and constant after; the centre line y = 6 m stays level."""
    x, y = grid(size_m)
    angle = np.radians(max_slope_deg) * np.clip((x - 3.0) / 3.0, 0.0, 1.0)
    height = (y - size_m / 2.0) * np.tan(angle)
    return Terrain(height=height, labels=np.zeros(x.shape, np.uint8), resolution=RES)


def boulder(centre: tuple[float, float] = (6.0, 6.0), diameter_m: float = 1.4,
            height_m: float = 0.7, size_m: float = 12.0) -> Terrain:
    """Flat soil with one half-ellipsoid rock (labelled rock)."""
    x, y = grid(size_m)
    rho2 = ((x - centre[0]) ** 2 + (y - centre[1]) ** 2) / (diameter_m / 2.0) ** 2
    height = height_m * np.sqrt(np.clip(1.0 - rho2, 0.0, None))
    labels = np.where(rho2 < 1.0, TerrainClass.ROCK, TerrainClass.SOIL).astype(np.uint8)
    return Terrain(height=height, labels=labels, resolution=RES)


def plane(slope_x: float, size_m: float = 12.0) -> Terrain:
    """A plane ``z = slope_x * x`` of soil."""
    x, _ = grid(size_m)
    return Terrain(height=slope_x * x, labels=np.zeros(x.shape, np.uint8), resolution=RES)


# ---- the builders themselves ------------------------------------------------------
def test_twisted_slope_reaches_its_angle_and_keeps_the_centre_level():
    t = twisted_slope(40.0)
    dy = 0.5
    for x in (7.0, 10.0):
        rise = t.height_at(np.array([x, 6.0 + dy])) - t.height_at(np.array([x, 6.0 - dy]))
        assert np.degrees(np.arctan(rise / (2 * dy))) == pytest.approx(40.0, abs=0.5)
        assert abs(t.height_at(np.array([x, 6.0]))) < 0.05
    assert t.height_at(np.array([2.0, 9.0])) == 0.0


def test_boulder_and_strip_labels():
    b = boulder()
    assert b.height.max() == pytest.approx(0.7, abs=0.01)
    assert b.label_at(np.array([6.0, 6.0])) == TerrainClass.ROCK
    s = flat(strip=(4.0, 9.0))
    assert s.label_at(np.array([5.0, 1.0])) == TerrainClass.SAND
    assert s.label_at(np.array([3.0, 1.0])) == TerrainClass.SOIL
