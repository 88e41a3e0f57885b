"""A :class:`~marstta.envs.terrain.Terrain` as a MuJoCo scene: heightfield, texture, rover.

The terrain is resampled to a physics resolution (about 0.05 m keeps the wheel
contacts stable and cheap) and becomes an ``hfield`` geom. MuJoCo's hfield samples
span ``[-size_x, size_x] x [-size_y, size_y]`` with ``ncol x nrow`` points and heights
``pos_z + data * size_z`` where ``data`` is normalised to [0, 1]; the first row of
``data`` is the lowest y. Terrain heights live at cell centres, so the hfield's
corner samples sit at the centres of the corner cells. The semantic texture covers
the hfield; the rover of ``assets/rover/rover.xml`` is added with its Navcams.

**What is drawn.** By default (``SceneSettings.visual_tile_m``) the physics hfield
``terrain`` collides but is not drawn: it sits in geom group :data:`COLLISION_GROUP`
(hidden by MuJoCo's default visualisation, like the rover's collision geoms) and has
no material. The ground is drawn by visual-only hfield tiles ``terrain_tile_<row>_<col>``
(about ``visual_tile_m`` square, ``contype = conaffinity = 0``, group 0, on the
jointless body ``terrain_tiles`` added after the rover, so that every physics id and the
collision pairs stay as they were). Each tile holds the physics samples of its square
(neighbours share their boundary samples: the same vertices, no overlap, no crack) and
its own crop of the scene texture at the full hfield's texel size. MuJoCo anchors an
hfield's texture at the geom's centre, so tiles cannot share the scene texture; each
crop is placed within a quarter texel of where the full hfield shows those texels (5 mm
with the Navcam's 2 cm texels; see :func:`tile_texture_window`). A renderer that draws
every tile sees the whole terrain (videos, previews); the Navcam renderer drops the
tiles it cannot see (:mod:`marstta.envs.navcam`). With ``visual_tile_m=None`` the
physics hfield itself is drawn with the texture, as before.
"""

from __future__ import annotations

import math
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
#: Friction and contact dimension of the ground geom: none, so that the other geom decides
#: (MuJoCo takes the larger of the two): a wheel's own (its ground's, see
#: :mod:`marstta.envs.terramechanics`), the chassis' and mast's 0.8.
GROUND_FRICTION = 0.0
GROUND_CONDIM = 1
#: Name of the physics heightfield (asset and geom).
TERRAIN_NAME = "terrain"
#: Prefix of the names of the visual tiles (hfield, texture, material and geom).
TILE_PREFIX = "terrain_tile_"
#: The jointless body that carries the visual tiles.
TILE_BODY = "terrain_tiles"
#: Geom group of the physics hfield when tiles draw the ground: MuJoCo's default
#: ``mjvOption.geomgroup`` shows groups 0-2 only (the rover's collision geoms are in 3).
COLLISION_GROUP = 3
#: Texels of the scene texture copied around each tile's own crop, so that texture
#: filtering at a tile's edge (bilinear, and mipmaps up to about 3 levels) reads the
#: true neighbouring texels instead of wrapping round the crop.
TILE_TEXTURE_PAD = 8


@dataclass(frozen=True)
class SceneSettings:
    """Scene construction settings.

    ``physics_resolution_m`` heightfield cell side (m); ``offscreen_size`` the largest
    offscreen render side in pixels; ``timestep_s`` the physics step (s);
    ``visual_tile_m`` 5.0: side (m) of the visual terrain tiles, rounded to whole
    physics cells and evened out over the terrain, or None to draw the physics hfield
    itself (one geom; no culling possible).
    """

    physics_resolution_m: float = 0.05
    offscreen_size: int = 1024
    timestep_s: float = 0.02
    visual_tile_m: float | None = 5.0

    def __post_init__(self) -> None:
        positive("physics_resolution_m", self.physics_resolution_m)
        positive("timestep_s", self.timestep_s)
        if self.visual_tile_m is not None:
            positive("visual_tile_m", self.visual_tile_m)
        if int(self.offscreen_size) != self.offscreen_size or self.offscreen_size < 16:
            raise ValueError(f"offscreen_size must be an integer >= 16, got {self.offscreen_size}")


@dataclass(frozen=True)
class Scene:
    """A compiled scene: the model, the terrain its heightfield was built from, the id
    of the physics hfield geom and the ids of the visual tile geoms (empty when the
    physics hfield is drawn)."""

    model: mujoco.MjModel
    physics_terrain: Terrain
    hfield_geom: int
    tile_geoms: tuple[int, ...] = ()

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


def tile_bounds(cells: int, tile_cells: int) -> np.ndarray:
    """Sample ranges of the tiles along one axis of an hfield of ``cells`` cells.

    Returns int (k + 1,) boundaries ``b``: tile ``i`` holds samples ``b[i] .. b[i + 1]``
    (both included), so neighbours share their boundary sample; ``k`` =
    ``round(cells / tile_cells)`` (at least 1) tiles of as equal sizes as whole cells allow.
    """
    k = max(1, int(round(cells / max(1, tile_cells))))
    return np.round(np.linspace(0, cells, k + 1)).astype(int)


def tile_texture_window(texels: int, lo: float, hi: float, pad: int = TILE_TEXTURE_PAD
                        ) -> tuple[np.ndarray, float, float]:
    """Which texels of one axis of the scene texture a tile's own texture copies.

    The full hfield maps its texture once over its extent: MuJoCo's texture generation
    for an hfield is linear in the geom's local coordinate, with the texture's middle
    at the geom's centre. ``lo``, ``hi`` are the tile's extent in texels of the scene
    texture (``texels`` along this axis, measured in the texture's own direction). The
    tile's texture is a window of ``n`` whole texels, ``pad`` beyond each side, whose
    middle must sit at the tile's centre: ``n`` (of two parities) and the start are
    chosen to put it as close as possible, within a quarter texel.

    Returns ``(index, repeat, shift)``: int (n,) texel indices (modulo ``texels``, so
    the outer edges filter as the full hfield's texture does, by wrapping round), the
    material's ``texrepeat`` along this axis (``(hi - lo) / n``, which keeps the texel
    size), and the remaining misregistration in texels (the tile's texture shows the
    scene texture moved by ``shift`` texels, ``|shift| <= 0.25``).
    """
    centre, extent = (lo + hi) / 2.0, hi - lo
    smallest = int(math.ceil(extent - 1e-9)) + 2 * pad
    best = None
    for n in (smallest, smallest + 1):
        start = int(round(centre - n / 2.0))
        shift = start + n / 2.0 - centre
        if best is None or abs(shift) < abs(best[2]) - 1e-12:
            best = (start, n, shift)
    start, n, shift = best
    return (start + np.arange(n)) % texels, extent / n, shift


def _take(a: np.ndarray, index: np.ndarray, axis: int) -> np.ndarray:
    """``np.take(a, index, axis)`` as a C-contiguous array; a slice when ``index`` is a run."""
    if index[-1] - index[0] == len(index) - 1:
        return np.ascontiguousarray(np.moveaxis(np.moveaxis(a, axis, 0)[index[0]:index[-1] + 1],
                                                0, axis))
    return np.ascontiguousarray(np.take(a, index, axis=axis))


def _add_tiles(spec: mujoco.MjSpec, phys: Terrain, height: np.ndarray, image: np.ndarray,
               tile_cells: int, z_bottom: float) -> list[tuple[str, np.ndarray]]:
    """Add the visual tiles of ``phys`` (heights ``height``) to ``spec``; return the
    (texture name, texels) to write into the compiled model."""
    rows, cols = height.shape
    res = phys.resolution
    ox, oy = phys.origin
    tex_h, tex_w = image.shape[:2]
    body = spec.worldbody.add_body(name=TILE_BODY)
    textures = []
    rb, cb = tile_bounds(rows - 1, tile_cells), tile_bounds(cols - 1, tile_cells)
    for i, (r0, r1) in enumerate(zip(rb[:-1], rb[1:], strict=True)):
        # texture rows run from the top (high y): fractions of the extent from the top
        ri, rep_y, _ = tile_texture_window(tex_h, (rows - 1 - r1) / (rows - 1) * tex_h,
                                           (rows - 1 - r0) / (rows - 1) * tex_h)
        band = _take(image, ri, axis=0)
        for j, (c0, c1) in enumerate(zip(cb[:-1], cb[1:], strict=True)):
            ci, rep_x, _ = tile_texture_window(tex_w, c0 / (cols - 1) * tex_w,
                                               c1 / (cols - 1) * tex_w)
            name = f"{TILE_PREFIX}{i}_{j}"
            data, z_min, z_range = hfield_data(height[r0:r1 + 1, c0:c1 + 1])
            spec.add_hfield(name=name, nrow=r1 - r0 + 1, ncol=c1 - c0 + 1,
                            size=[(c1 - c0) * res / 2.0, (r1 - r0) * res / 2.0, z_range,
                                  z_min - z_bottom],
                            userdata=data.tolist())
            crop = _take(band, ci, axis=1)
            spec.add_texture(name=name, type=mujoco.mjtTexture.mjTEXTURE_2D,
                             builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT, rgb1=[0.5, 0.5, 0.5],
                             width=crop.shape[1], height=crop.shape[0], nchannel=3)
            mat = spec.add_material(name=name, texrepeat=[rep_x, rep_y], texuniform=False)
            mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
            body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=name,
                          material=name, contype=0, conaffinity=0, group=0, mass=0.0,
                          pos=[ox + (c0 + c1 + 1) * res / 2.0, oy + (r0 + r1 + 1) * res / 2.0,
                               z_min])
            textures.append((name, crop))
    return textures


def build_scene(terrain: Terrain, settings: SceneSettings | None = None,
                texture: np.ndarray | None = None) -> Scene:
    """Compile the rover on ``terrain``.

    Parameters
    ----------
    terrain : the ground truth terrain (any resolution).
    settings : physics resolution, timestep, offscreen size and visual tiles.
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
    spec.add_hfield(name=TERRAIN_NAME, nrow=rows, ncol=cols,
                    size=[(cols - 1) * res / 2.0, (rows - 1) * res / 2.0, z_range, HFIELD_BASE_M],
                    userdata=data.tolist())
    # MuJoCo's texture rows run from the top of the image (highest v): flip ours.
    image = np.ascontiguousarray(tex[::-1])
    tiled = settings.visual_tile_m is not None
    if not tiled:
        # The texture is declared empty here and its texels written into the compiled model.
        spec.add_texture(name=TERRAIN_NAME, type=mujoco.mjtTexture.mjTEXTURE_2D,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT, rgb1=[0.5, 0.5, 0.5],
                         width=image.shape[1], height=image.shape[0], nchannel=3)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=list(SKY_RGB),
                     rgb2=[0.35, 0.25, 0.2], width=256, height=256)
    if tiled:  # the tiles draw the ground; the physics hfield only collides
        visual: dict = {"group": COLLISION_GROUP, "rgba": [0.6, 0.3, 0.3, 0.4]}
        textures = _add_tiles(spec, phys, phys.height, image,
                              int(round(settings.visual_tile_m / res)), z_min - HFIELD_BASE_M)
    else:
        mat = spec.add_material(name=TERRAIN_NAME, texrepeat=[1.0, 1.0], texuniform=False)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = TERRAIN_NAME
        visual, textures = {"group": 0, "material": TERRAIN_NAME}, [(TERRAIN_NAME, image)]
    ox, oy = phys.origin
    spec.worldbody.add_geom(
        name=TERRAIN_NAME, type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname=TERRAIN_NAME,
        pos=[ox + cols * res / 2.0, oy + rows * res / 2.0, z_min],
        contype=1, conaffinity=1, condim=GROUND_CONDIM, friction=[GROUND_FRICTION, 0.005, 0.0001],
        **visual)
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
    for name, texels in textures:
        t = model.texture(name)
        model.tex_data[t.adr[0]:t.adr[0] + texels.size] = texels.ravel()
    tiles = tuple(model.geom(name).id for name, _ in textures) if tiled else ()
    return Scene(model=model, physics_terrain=phys, hfield_geom=model.geom(TERRAIN_NAME).id,
                 tile_geoms=tiles)


def tile_geoms(model: mujoco.MjModel) -> np.ndarray:
    """int ids of the visual tile geoms of a model built by :func:`build_scene` (by
    their names; empty for any other model or for ``visual_tile_m=None``)."""
    names = (model.geom(i).name for i in range(model.ngeom))
    return np.array([i for i, n in enumerate(names) if n.startswith(TILE_PREFIX)], dtype=int)
