"""A :class:`~marstta.envs.terrain.Terrain` as a MuJoCo scene: heightfield, texture, rover.

The terrain is resampled to a physics resolution (about 0.05 m keeps the wheel
contacts stable and cheap) and becomes an ``hfield`` geom. MuJoCo's hfield samples
span ``[-size_x, size_x] x [-size_y, size_y]`` with ``ncol x nrow`` points and heights
``pos_z + data * size_z`` where ``data`` is normalised to [0, 1]; the first row of
``data`` is the lowest y. Terrain heights live at cell centres, so the hfield's
corner samples sit at the centres of the corner cells. The semantic texture covers
the hfield; the rover of ``assets/rover/rover.xml`` is added with its Navcams.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from marstta.core.classes import CLASS_COLORS
from marstta.core.validation import positive

from .rover import ROVER_XML
from .terrain import Terrain

#: Depth (m) of the solid block under the lowest point of the heightfield.
HFIELD_BASE_M = 0.5
#: Smallest elevation range (m) handed to MuJoCo (a flat terrain still needs one).
MIN_ELEVATION_RANGE_M = 1e-3
#: Largest texture side in texels; finer semantic maps are subsampled.
MAX_TEXTURE_SIDE = 2048
#: Mars sky and light colours (RGB in [0, 1]).
SKY_RGB = (0.80, 0.62, 0.45)
SUN_DIRECTION = (-0.4, 0.3, -1.0)
#: Friction of the ground geom: low, so that a wheel's own (soil-dependent) friction
#: decides, MuJoCo combining the two by their maximum.
GROUND_FRICTION = 0.05


@dataclass(frozen=True)
class SceneSettings:
    """Scene construction settings.

    ``physics_resolution_m`` heightfield cell side (m); ``offscreen_size`` the largest
    offscreen render side in pixels; ``timestep_s`` the physics step (s).
    """

    physics_resolution_m: float = 0.05
    offscreen_size: int = 1024
    timestep_s: float = 0.02

    def __post_init__(self) -> None:
        positive("physics_resolution_m", self.physics_resolution_m)
        positive("timestep_s", self.timestep_s)
        if int(self.offscreen_size) != self.offscreen_size or self.offscreen_size < 16:
            raise ValueError(f"offscreen_size must be an integer >= 16, got {self.offscreen_size}")


@dataclass(frozen=True)
class Scene:
    """A compiled scene: the model and the terrain its heightfield was built from."""

    model: mujoco.MjModel
    physics_terrain: Terrain
    hfield_geom: int

    def new_data(self) -> mujoco.MjData:
        """A fresh simulation state of the model (for kinematic captures and rollouts)."""
        return mujoco.MjData(self.model)


def physics_terrain(terrain: Terrain, resolution_m: float) -> Terrain:
    """``terrain`` at ``resolution_m``, or unchanged when it is already that coarse."""
    if terrain.resolution >= resolution_m * (1.0 - 1e-9):
        return terrain
    return terrain.resample(resolution_m)


def hfield_data(height: np.ndarray) -> tuple[np.ndarray, float, float]:
    """MuJoCo hfield data of a height grid.

    Returns ``(data, z_min, z_range)``: float32 (rows * cols,) normalised to [0, 1],
    row-major with row 0 at the lowest y (the grid convention and MuJoCo's agree), so
    that height = ``z_min + data * z_range``.
    """
    h = np.asarray(height, dtype=np.float64)
    z_min = float(h.min())
    z_range = max(float(h.max()) - z_min, MIN_ELEVATION_RANGE_M)
    return ((h - z_min) / z_range).astype(np.float32).ravel(), z_min, z_range


def semantic_texture(terrain: Terrain) -> np.ndarray:
    """uint8 (H, W, 3) class-colour texture of ``terrain``, row 0 at the lowest y."""
    step = max(1, int(np.ceil(max(terrain.shape) / MAX_TEXTURE_SIDE)))
    return CLASS_COLORS[terrain.labels[::step, ::step]]


def build_scene(terrain: Terrain, settings: SceneSettings | None = None,
                texture: np.ndarray | None = None) -> Scene:
    """Compile the rover on ``terrain``.

    Parameters
    ----------
    terrain : the ground truth terrain (any resolution).
    settings : physics resolution, timestep and offscreen size.
    texture : uint8 (H, W, 3) image draped over the terrain, row 0 at the lowest y;
        defaults to the class colours of the labels.
    """
    settings = SceneSettings() if settings is None else settings
    if not isinstance(terrain, Terrain):
        raise ValueError(f"terrain must be a Terrain, got {type(terrain).__name__}")
    phys = physics_terrain(terrain, settings.physics_resolution_m)
    rows, cols = phys.shape
    if rows < 2 or cols < 2:
        raise ValueError(f"terrain needs at least 2 x 2 physics cells, got {phys.shape}")
    tex = semantic_texture(terrain) if texture is None else np.asarray(texture)
    if tex.ndim != 3 or tex.shape[2] != 3 or tex.dtype != np.uint8:
        raise ValueError(f"texture must be uint8 (H, W, 3), got {tex.dtype} {tex.shape}")

    spec = mujoco.MjSpec.from_file(str(ROVER_XML))
    spec.option.timestep = settings.timestep_s
    data, z_min, z_range = hfield_data(phys.height)
    res = phys.resolution
    spec.add_hfield(name="terrain", nrow=rows, ncol=cols,
                    size=[(cols - 1) * res / 2.0, (rows - 1) * res / 2.0, z_range, HFIELD_BASE_M],
                    userdata=data.tolist())
    # MuJoCo's texture rows run from the top of the image (highest v): flip ours.
    image = np.ascontiguousarray(tex[::-1])
    # The texture is declared empty here and its texels written into the compiled model.
    spec.add_texture(name="terrain", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT, rgb1=[0.5, 0.5, 0.5],
                     width=image.shape[1], height=image.shape[0], nchannel=3)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=list(SKY_RGB),
                     rgb2=[0.35, 0.25, 0.2], width=256, height=256)
    mat = spec.add_material(name="terrain", texrepeat=[1.0, 1.0], texuniform=False)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "terrain"
    ox, oy = phys.origin
    spec.worldbody.add_geom(
        name="terrain", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain",
        material="terrain", pos=[ox + cols * res / 2.0, oy + rows * res / 2.0, z_min],
        contype=1, conaffinity=1, condim=3, group=0,
        friction=[GROUND_FRICTION, 0.005, 0.0001])
    spec.worldbody.add_light(name="sun", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             pos=[0.0, 0.0, 50.0],
                             dir=list(SUN_DIRECTION), diffuse=[0.9, 0.8, 0.7],
                             castshadow=0)
    spec.visual.global_.offwidth = settings.offscreen_size
    spec.visual.global_.offheight = settings.offscreen_size
    spec.visual.headlight.ambient = [0.35, 0.3, 0.28]
    spec.visual.rgba.haze = [*SKY_RGB, 1.0]
    spec.visual.map.zfar = 200.0
    model = spec.compile()
    tex = model.texture("terrain")
    model.tex_data[tex.adr[0]:tex.adr[0] + image.size] = image.ravel()
    return Scene(model=model, physics_terrain=phys, hfield_geom=model.geom("terrain").id)
