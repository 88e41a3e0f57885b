"""Small hand-built scenes for the Navcam tests: terrains, textures and rover poses."""

from __future__ import annotations

import math

import numpy as np

from marstta.core.classes import TerrainClass
from marstta.core.rover import RoverSpec
from marstta.envs import SceneSettings, Terrain, build_scene, terrain_texture
from marstta.envs.navcam import NavcamParams, set_rover_pose

RES = 0.05
SIZE_M = 12.0
#: Navcam side used by the tests (pixels); small, rendering on the CPU is slow.
PIXELS = 192
NAVCAM = NavcamParams(PIXELS, PIXELS)
#: Texture resolution (m per texel): fine enough for stereo at a few metres.
TEXEL_M = 0.02


def centres(size_m: float = SIZE_M) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre x, y (n, n) of a square terrain at ``RES``."""
    c = (np.arange(int(round(size_m / RES))) + 0.5) * RES
    return np.meshgrid(c, c)


def flat(labels: np.ndarray | None = None, size_m: float = SIZE_M) -> Terrain:
    """Flat ground at z = 0 (soil unless ``labels`` says otherwise)."""
    x, _ = centres(size_m)
    lab = np.zeros(x.shape, np.uint8) if labels is None else labels
    return Terrain(height=np.zeros(x.shape), labels=lab, resolution=RES)


def blocks(corners: list[tuple[float, float]], side_m: float, height_m: float,
           size_m: float = SIZE_M) -> Terrain:
    """Flat soil with square flat-topped blocks (rock) of ``side_m`` whose lower-left
    corners are ``corners`` (x, y)."""
    x, y = centres(size_m)
    h = np.zeros(x.shape)
    lab = np.zeros(x.shape, np.uint8)
    for cx, cy in corners:
        inside = (x >= cx) & (x < cx + side_m) & (y >= cy) & (y < cy + side_m)
        h[inside] = height_m
        lab[inside] = TerrainClass.ROCK
    return Terrain(height=h, labels=lab, resolution=RES)


def compile_scene(terrain: Terrain, textured: bool = True):
    """(scene, data) of ``terrain`` with the semantic texture (or a uniform grey one)."""
    if textured:
        tex = terrain_texture(terrain, texel_size_m=TEXEL_M, seed=1)
    else:
        tex = np.full((64, 64, 3), 128, np.uint8)
    import mujoco  # after marstta.envs, which picks the GL backend

    scene = build_scene(terrain, SceneSettings(offscreen_size=PIXELS), tex)
    return scene, mujoco.MjData(scene.model)


def place(scene, data, x: float, y: float, yaw: float, pitch: float = 0.0) -> None:
    """Rover chassis level (or pitched) at ride height above the ground at (x, y)."""
    ground = float(scene.physics_terrain.height_at(np.array([x, y])))
    set_rover_pose(scene.model, data, np.array([x, y, ground + RoverSpec().ride_height_m]),
                   yaw, pitch)


YAW_90 = math.pi / 2.0
