"""The rover's online 2.5D map from its Navcam: render, match, reproject, fuse.

:class:`NavcamMapper` ties the pieces together for the environment: one Navcam
capture per :meth:`NavcamMapper.update`, SGBM stereo (:mod:`marstta.tta.stereo`),
the world-frame cloud by the rover pose (with optional random-walk pose error), and
the incremental map fusion of :class:`marstta.tta.MapFusion` over the terrain's
extent. Per-point labels come from a classifier applied to the left image (a
``labeller`` passed to :meth:`NavcamMapper.update`), or from the ground truth
(``oracle_labels``: ``"pixels"`` renders the segmentation and labels every pixel,
exact but slow; ``"points"`` gives each reconstructed point the class of the terrain
under it, cheap), or are left unknown; points of pixels labelled sky or rover are
dropped, and so are points within ``rover_clearance_m`` of the rover (its own body).
At reset the rover surveys the ground all round (:meth:`NavcamMapper.survey`, a
panorama of ``panorama_frames`` captures with the mast turning), as rovers do before
a traverse; while driving it takes one forward capture per update.

The Navcam draws the terrain only to ``draw_margin_m`` beyond the stereo's
``max_range_m`` (:attr:`NavcamMapperParams.draw_margin_m`): deeper ground would give
points the matcher discards anyway, and each terrain tile not drawn makes a
software-rendered frame cheaper (:mod:`marstta.envs.navcam`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from marstta.core.classes import TerrainClass, check_labels
from marstta.core.validation import integer_at_least, non_negative, positive
from marstta.tta import CloudFilterParams, FusionParams, GridMap, MapFusion
from marstta.tta.stereo import PoseNoise, StereoCloud, StereoParams, match, perturb_pose, to_world

from .navcam import NavcamFrame, NavcamParams, NavcamRenderer
from .navcam_labels import pixel_labels
from .terrain import Terrain

#: A terrain classifier: left RGB image uint8 (H, W, 3) -> class ids uint8 (H, W).
Labeller = Callable[[np.ndarray], np.ndarray]
#: Classes whose pixels are never mapped (stereo fattening puts them on the ground).
NOT_GROUND = (TerrainClass.SKY, TerrainClass.ROVER)
#: Ground-truth labelling modes (None: no oracle).
ORACLES = (None, "pixels", "points")


def _default_fusion() -> FusionParams:
    # voxels of half a map cell (the TTA core's choice for its 0.02 m grid)
    return FusionParams(cloud=CloudFilterParams(voxel_size_m=0.025))


@dataclass(frozen=True)
class NavcamMapperParams:
    """Settings of the Navcam mapping pipeline.

    ``resolution_m`` 0.05 map cell (the terrain presets' resolution); ``navcam`` image
    size and names; ``stereo`` matching; ``fusion`` filtering, per-cell storage and
    IDW fill; ``pose_noise`` per-update increment of the pose error; ``oracle_labels``
    (None, ``"pixels"`` or ``"points"``) labels points with the ground truth when no
    classifier output is given; ``rover_clearance_m`` 1.0: points closer than this
    (horizontally) to the rover are its own body (its deck and wheels, in view when
    the mast turns) and are dropped, whatever labels them (the env passes its rover's
    :attr:`~marstta.core.rover.RoverSpec.body_radius_m` plus a margin);
    ``draw_margin_m`` 3.0: the Navcam draws the terrain to ``stereo.max_range_m`` plus
    this depth (m; the margin keeps the matching windows and SGBM's paths near the range
    limit on the same ground as with everything drawn), unless ``navcam.draw_range_m``
    is set; None draws to the horizon. ``panorama_frames``: the captures of a
    :meth:`NavcamMapper.survey`, the mast turned 360 / n degrees between them; None (the
    default) takes as many as leave no unseen strip between frames beyond
    ``panorama_near_m`` 2.0 from the mast (:meth:`NavcamMapper.panorama_frames`; the
    navigator's blind radius), 1 looks straight ahead only.
    """

    resolution_m: float = 0.05
    navcam: NavcamParams = field(default_factory=NavcamParams)
    stereo: StereoParams = field(default_factory=StereoParams)
    fusion: FusionParams = field(default_factory=_default_fusion)
    pose_noise: PoseNoise = field(default_factory=PoseNoise)
    oracle_labels: str | None = None
    rover_clearance_m: float = 1.0
    draw_margin_m: float | None = 3.0
    panorama_frames: int | None = None
    panorama_near_m: float = 2.0

    def __post_init__(self) -> None:
        positive("resolution_m", self.resolution_m)
        if self.panorama_frames is not None:
            integer_at_least("panorama_frames", self.panorama_frames, 1)
        positive("panorama_near_m", self.panorama_near_m)
        positive("rover_clearance_m", self.rover_clearance_m)
        if self.draw_margin_m is not None:
            non_negative("draw_margin_m", self.draw_margin_m)
        if self.oracle_labels not in ORACLES:
            raise ValueError(f"oracle_labels must be one of {ORACLES}, got {self.oracle_labels!r}")
        for name, kind in (("navcam", NavcamParams), ("stereo", StereoParams),
                           ("fusion", FusionParams), ("pose_noise", PoseNoise)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name} must be a {kind.__name__}")

    def drawn_navcam(self) -> NavcamParams:
        """The renderer's settings: ``navcam`` with its draw range set to
        ``stereo.max_range_m + draw_margin_m`` when it has none (and the margin is set)."""
        if self.navcam.draw_range_m is not None or self.draw_margin_m is None:
            return self.navcam
        return replace(self.navcam, draw_range_m=self.stereo.max_range_m + self.draw_margin_m)


class NavcamMapper:
    """Builds the global map of ``terrain``'s extent from the Navcam of ``model``.

    Parameters
    ----------
    model, data : the compiled scene (:func:`marstta.envs.build_scene`) and its state;
        ``data`` is read at every :meth:`update`, never written.
    terrain : the ground truth, used only for the map extent and for oracle labels.
    params : pipeline settings.
    rng : draws the RANSAC samples and the pose error.
    terrain_geom : id of the heightfield geom (default: the geom named ``terrain``).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, terrain: Terrain,
                 params: NavcamMapperParams | None = None,
                 rng: np.random.Generator | None = None,
                 terrain_geom: int | None = None) -> None:
        self.params = NavcamMapperParams() if params is None else params
        if not isinstance(terrain, Terrain):
            raise ValueError(f"terrain must be a Terrain, got {type(terrain).__name__}")
        self.model, self.data, self.terrain = model, data, terrain
        self.rng = np.random.default_rng(0) if rng is None else rng
        self.terrain_geom = model.geom("terrain").id if terrain_geom is None else terrain_geom
        self.renderer = NavcamRenderer(model, self.params.drawn_navcam())
        self.rig = self.renderer.rig
        self.reset()

    def reset(self) -> None:
        """Forget the map and the pose drift (a new episode on the same scene)."""
        res = self.params.resolution_m
        t = self.terrain
        shape = (int(math.ceil(t.size_m[1] / res - 1e-9)),
                 int(math.ceil(t.size_m[0] / res - 1e-9)))
        self.fusion = MapFusion(shape, res, t.origin, self.params.fusion)
        self._drift = np.eye(4)
        self.last_frame: NavcamFrame | None = None
        self.last_cloud: StereoCloud | None = None

    @property
    def grid(self) -> GridMap:
        """The map: layers ``elevation``, ``label``, ``count``, ``spread_m``."""
        return self.fusion.grid

    def estimated_pose(self, world_from_rover: np.ndarray) -> np.ndarray:
        """The rover pose the mapper believes: the true pose with the current drift."""
        return world_from_rover @ self._drift

    def panorama_frames(self) -> int:
        """The captures of a survey: ``panorama_frames`` when set, else the fewest that
        map the ground all round from ``panorama_near_m`` to the stereo's range.

        A frame maps only what both cameras see. The cameras sit half a baseline either
        side of the mast axis, so neighbouring frames' edges are parallel when the mast
        turns by the full field of view (45 deg), and leave a strip about a baseline wide
        unseen; the frames must overlap by the angle that closes the strip at
        ``panorama_near_m``. Checked in the ground plane on rings of points (the camera's
        tilt only widens what it sees near the rover)."""
        p = self.params
        if p.panorama_frames is not None:
            return p.panorama_frames
        rig = self.rig
        f, cx = float(rig.K[0, 0]), float(rig.K[0, 2])
        half = math.atan(min(cx, rig.width - 1 - cx) / f)  # horizontal half field, rad
        offset = np.eye(4)
        offset[0, 3] = rig.baseline_m
        cameras = (rig.rover_from_left, rig.rover_from_left @ offset)
        mast = self.renderer.mast_pose(0.0)  # identity: the unpanned rig
        centre = (cameras[0][:2, 3] + cameras[1][:2, 3]) / 2
        angle = np.radians(np.arange(0.0, 360.0, 0.25))
        radius = np.linspace(p.panorama_near_m, p.stereo.max_range_m, 8)
        ring = centre + (radius[:, None, None]
                         * np.stack([np.cos(angle), np.sin(angle)], axis=-1)).reshape(-1, 2)
        for n in range(1, 65):
            seen = np.zeros(len(ring), bool)
            for k in range(n):
                turn = self.renderer.mast_pose(2.0 * math.pi * k / n) @ mast
                both = np.ones(len(ring), bool)
                for cam in cameras:
                    pose = turn @ cam
                    axis = pose[:2, 2] / max(float(np.hypot(*pose[:2, 2])), 1e-12)
                    d = ring - pose[:2, 3]
                    cos = (d @ axis) / np.maximum(np.hypot(*d.T), 1e-12)
                    both &= cos > math.cos(half)
                seen |= both
            if seen.all():
                return n
        raise ValueError(f"no panorama of up to 64 frames maps the ground beyond "
                         f"{p.panorama_near_m} m")

    def survey(self, labeller: Labeller | None = None) -> GridMap:
        """A panorama, as a rover takes before a traverse: :meth:`panorama_frames`
        captures (:meth:`update`), the mast turned from straight ahead by equal steps all
        round. Returns :attr:`grid`."""
        n = self.panorama_frames()
        for k in range(n):
            self.update(labeller, pan_rad=math.remainder(2.0 * math.pi * k / n, 2.0 * math.pi))
        return self.grid

    def update(self, labeller: Labeller | None = None, pan_rad: float = 0.0) -> GridMap:
        """Capture a stereo pair at the current state, the mast turned by ``pan_rad``
        (rad, positive to the left), and fuse it into the map.

        ``labeller`` maps the left RGB image (H, W, 3) to its per-pixel class ids,
        uint8 (H, W) (the terrain classifier); None uses the ground truth if
        ``oracle_labels`` is set, else leaves the points unlabelled. Returns :attr:`grid`.
        """
        p = self.params
        oracle = p.oracle_labels if labeller is None else None
        pixels = oracle == "pixels"
        frame = self.renderer.render(self.data, depth=pixels, segmentation=pixels,
                                     pan_rad=pan_rad)
        labels = None
        if pixels:
            labels = pixel_labels(frame, self.renderer, self.terrain, self.terrain_geom)
        elif labeller is not None:
            labels = np.asarray(labeller(frame.left))
            if labels.shape != (self.rig.height, self.rig.width):
                raise ValueError(f"labeller must return {self.rig.height} x {self.rig.width} "
                                 f"labels, got {labels.shape}")
            check_labels(labels, name="labeller output")
        cloud = match(frame.left, frame.right, self.rig, p.stereo)
        if p.pose_noise.translation_m > 0.0 or p.pose_noise.rotation_deg > 0.0:
            self._drift = perturb_pose(self._drift, p.pose_noise, self.rng)
        world_from_rover = self.estimated_pose(frame.world_from_rover)
        world = to_world(cloud.points, self.renderer.world_from_left(frame, world_from_rover))
        # the rover's own body (its deck and wheels, in view when the mast turns)
        keep = np.hypot(*(world[:, :2] - world_from_rover[:2, 3]).T) > p.rover_clearance_m
        point_labels = None
        if labels is not None:  # sky and rover pixels cannot be ground: drop their points
            point_labels = cloud.sample(labels)
            keep &= ~np.isin(point_labels, NOT_GROUND)
            point_labels = point_labels[keep]
        elif oracle == "points":
            t = self.terrain
            lo, hi = np.array(t.origin), np.array(t.origin) + np.array(t.size_m)
            keep &= (world[:, :2] >= lo).all(axis=1) & (world[:, :2] < hi).all(axis=1)
        world = world[keep]
        if oracle == "points":
            point_labels = self.terrain.label_at(world[:, :2])
        self.fusion.integrate(world, self.rng, point_labels)
        self.last_frame, self.last_cloud = frame, cloud
        return self.grid

    def close(self) -> None:
        """Release the renderer."""
        self.renderer.close()
