"""``MarsTTA-v0``: a six-wheel Mars rover driving over a procedural terrain in MuJoCo."""

from __future__ import annotations

import hashlib
import math
import os
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces, utils

from marstta.core.grid import ELEVATION, GROUND, LABEL, GridMap
from marstta.core.rover import RoverSpec
from marstta.core.validation import float_array
from marstta.tta.classifier import make_classifier
from marstta.tta.stereo import StereoParams

from . import rendering
from .config import MarsTTAConfig
from .map_lookup import MapPatch, layer_values
from .navcam import NavcamParams
from .navcam_mapper import NavcamMapperParams
from .outcomes import CollisionCounter, EntrapmentWindow
from .perception import GroundTruthMap, NavcamMap
from .rover import MARS_GRAVITY, STEERED, WHEELS, check_model, wheel_commands
from .scene import MAX_TEXTURE_SIDE, Scene, SceneSettings, build_scene
from .soils import GROUNDS, SAND_KINDS_KEY, ground_map
from .tasks import ReferencePlan, Task, TaskSampler
from .terrain import Terrain, check_difficulty, generate_terrain, terrain_texture
from .terramechanics import BRAKED_SPIN_RADPS, WheelParams, WheelSoil

#: MuJoCo warnings that mean the simulation diverged (MuJoCo then resets the data).
_DIVERGENCE_WARNINGS = np.array([mujoco.mjtWarning.mjWARN_BADQPOS,
                                 mujoco.mjtWarning.mjWARN_BADQVEL,
                                 mujoco.mjtWarning.mjWARN_BADQACC], np.int64)

#: Texel size (m) of the terrain texture when the Navcam maps: stereo needs fine texture.
NAVCAM_TEXEL_M = 0.02

#: Contact faces steeper than this (degrees from horizontal) count as obstacle faces.
IMPACT_FACE_DEG = 45.0

#: Margin (m) beyond the rover's body radius within which Navcam points are its own.
BODY_MARGIN_M = 0.15

#: Terrains a reset may generate before it gives up finding a task on one.
MAX_TERRAIN_DRAWS = 4

#: The keys of ``reset(options=...)`` (see the class docstring); any other is refused.
RESET_OPTIONS = ("terrain", "terrain_seed", "start", "goal", "difficulty", "path",
                 "terrain_sha256")


@dataclass(frozen=True)
class _World:
    """What the env builds once per terrain: its scene, the analysed ground truth, the
    wheel-ground layers, the task sampler and its feasibility check (kept by the terrain
    pool)."""

    terrain: Terrain
    scene: Scene
    truth: GroundTruthMap
    labels: GridMap
    tasks: TaskSampler
    reference: ReferencePlan


def map_margin(rover: RoverSpec, resolution: float) -> float:
    """The distance (m) from the terrain's edge within which the rover's centre ends an
    episode ``left_map``: half the rover's length, a wheel radius and a heightfield cell
    of ``resolution`` (m)."""
    return rover.length_m / 2.0 + rover.wheel_radius_m + resolution


def wheel_grounds(terrain: Terrain) -> np.ndarray:
    """Wheel-model ground id per cell (uint8, the terrain's shape): sand kinds from the
    terrain's metadata, else drawn from its seed with its generation's weights."""
    return ground_map(terrain.labels, terrain.seed, terrain.metadata.get(SAND_KINDS_KEY),
                      terrain.params.get("sand_kind_weights"))


def terrain_sha256(terrain: Terrain) -> str:
    """SHA-256 (hex) of ``terrain`` as the wheels meet it: the bytes of its height
    (float32) and label (uint8) arrays and of its :func:`wheel_grounds` (the sand kinds)."""
    h = hashlib.sha256()
    for a in (terrain.height, terrain.labels, wheel_grounds(terrain)):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _euler(xmat: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in radians of a 3x3 rotation (x forward, y left, z up)."""
    r = xmat.reshape(3, 3)
    roll = math.atan2(r[2, 1], r[2, 2])
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


class MarsTTAEnv(gym.Env, utils.EzPickle):
    """A Mars rover in MuJoCo on a procedural terrain, scored on collisions, roll-overs,
    sand entrapment and time.

    The rover is a six-wheel rocker-bogie (``assets/rover/rover.xml``, 183 kg, Mars
    gravity; its dimensions, R_mr and top speed are ``rover``, a
    :class:`~marstta.core.rover.RoverSpec`) on a heightfield from
    :func:`marstta.envs.generate_terrain`. On soft ground each wheel's traction, lateral
    force, resisting torque and sinkage come from the Wong-Reece wheel model at the slip,
    slip angle and load MuJoCo measures for it, every physics step
    (:mod:`marstta.envs.terramechanics`); the ground under each class is
    :data:`marstta.envs.soils.CLASS_GROUND`, each sand patch drawing a kind (firm, loose,
    drift) from the terrain's seed with its generation's ``sand_kind_weights`` (or from
    its metadata's ``"sand_patch_kinds"``: one kind for all patches or a list, see
    :func:`marstta.envs.soils.sand_patches`). Rigid
    ground (bedrock, rocks, ridges) keeps
    MuJoCo's Coulomb contact. Wheels sink in sand; where the pull at the slip cannot
    overcome compaction resistance and grade the rover slows, digs in and stalls while
    its wheels keep spinning.

    ## Action space
    ``Box(-1, 1, (2,), float32)``:

    | index | action |
    |---|---|
    | 0 | speed, fraction of ``rover.max_speed_mps`` (negative reverses) |
    | 1 | steering, fraction of theta_ma = atan(L / R_mr) (paper eq 16), left positive |

    The path curvature is ``tan(a1 theta_ma) / L``, so at most 1 / R_mr.

    ## Observation space
    ``Dict``:

    | key | shape | content |
    |---|---|---|
    | ``state`` | (13,) | x, y, z (m), roll, pitch (rad), sin yaw, cos yaw, body-frame |
    |  |  | linear (3, m/s) and angular (3, rad/s) velocity |
    | ``goal`` | (3,) | goal in the heading frame: forward, left, distance (m) |
    | ``local_map`` | (2, N, N) | [0] elevation relative to the ground under the rover |
    |  |  | (m), [1] TTA-GEP cost in [0, 1] (1 outside the map) |
    | ``wide_map`` | (2, M, M) | the same, coarse: only with ``wide_map_cells`` M > 0 |
    | ``navcam_left/right`` | (H, W, 3) uint8 | only with ``navcam_images=True`` |

    The map patch is egocentric: ``N = map_patch_cells`` cells of
    ``map_patch_resolution_m``, centred on the rover, row index along the rover's
    left (+y), column along its forward axis (+x). ``wide_map`` is a second such patch,
    ``wide_map_cells`` cells of ``wide_map_resolution_m`` (32 of 0.8 m reach 12.8 m to
    each side), each cell the mean of the map cells round its centre (a sand patch shows
    as its share of the cell; :mod:`marstta.envs.map_lookup`): a view wide enough to see
    a detour start.

    With ``perception="ground_truth"`` (default) the map patch comes from the
    privileged terrain: its cost map (``terrain_features`` + ``gep_cost`` at
    ``cost_map_resolution_m``) is computed once per terrain and cropped each step.
    With ``perception="navcam"`` it comes from the map the rover builds itself: a
    Navcam stereo pair every ``navcam_map_every`` steps, SGBM, the section 3.2
    projection and IDW (:class:`marstta.envs.perception.NavcamMap`), its labels from
    ``classifier`` (oracle by default, the learned network, or none);
    unseen cells have elevation 0 and the analysis' ``unknown_cost``. Either map is
    ``env.unwrapped.perception`` for planning agents.

    ## Rewards
    | term | value |
    |---|---|
    | progress | ``progress_per_m`` x (decrease of the distance to the goal, m) |
    | time | ``-time_per_s`` x ``control_dt_s`` per step |
    | collision | ``-collision`` per new collision |
    | roll-over | ``-rollover`` on termination by roll-over |
    | entrapment | ``-entrapment`` on termination by entrapment |
    | success | ``+success`` on reaching the goal |

    ## Episode end
    Terminated when the goal is within ``goal_tolerance_m`` (``info["is_success"]``),
    when roll or pitch exceed their limits (``rolled_over``), or when the rover is
    entrapped: over the last ``entrapment_window_s`` (T = 10 s) it travelled less than
    ``entrapment_progress_m`` (0.1 m, forwards and backwards counted) while commanded at least
    ``entrapment_min_throttle`` (0.5) of its top speed, its wheels turning at least
    ``entrapment_min_spin`` (0.8) of their commanded rate (mean over the window and the
    driven wheels): it drives and spins but does not move. Truncated by ``TimeLimit``
    (``max_episode_steps``), when the rover leaves the map, or when the simulation
    diverges (``info["sim_unstable"]``).

    ## Info (every step)
    ``collisions`` (count so far: chassis or mast contacts with the ground, rocks and
    ridges included, and wheel impacts above ``impact_load_factor`` times the static
    wheel load), ``rolled_over``, ``entrapped``, ``is_success``, ``sim_unstable``,
    ``sinkage`` (mean over the wheels, m), ``sinkage_per_wheel``, ``slip`` (mean of
    ``slip_per_wheel`` over the driven wheels), ``slip_per_wheel`` (each wheel's
    longitudinal slip ``(r w - v) / max(|r w|, |v|, floor)`` from its spin rate and its
    hub's ground speed in MuJoCo, mean over the step; skidding negative),
    ``spin_ratio`` (measured over commanded spin of the driven wheels, 0 when none is
    driven), ``curvature_command`` (the path curvature the step's steering commands,
    1/m, left positive; 0 after a reset), ``distance_driven`` (m), ``sim_time`` (s),
    ``goal_distance`` (m), ``wheel_classes`` and ``wheel_grounds`` (index of
    :data:`marstta.envs.soils.GROUNDS`) under each wheel.

    ## Reset options
    ``terrain`` (a :class:`Terrain` or the path of a saved one), ``terrain_seed`` (the
    generated terrain of this seed), ``start`` (x, y, yaw),
    ``goal`` (x, y), ``difficulty`` (a preset name), ``path`` ((K, 2) planned path,
    drawn by ``rgb_array``), ``terrain_sha256`` (the terrain must hash to this
    :attr:`terrain_sha256`: a frozen task, e.g. of suite v2, runs on its own terrain or
    not at all); another key, a start or goal off the map (nearer the terrain's edge
    than ``env.map_margin_m``, where the episode would end ``left_map``) or a digest
    mismatch raises ``ValueError``. Without ``terrain`` or ``terrain_seed`` a reset
    generates a terrain (each reset, or only the first with ``new_terrain_each_reset=False``): a new
    seed from ``self.np_random``, or with ``terrain_pool=K`` one of K fixed seeds, whose
    scene, analysis and task sampler are built once and kept (a pooled reset then costs
    the task draw and the settling alone). Unset start and goal are drawn from ``self.np_random``
    on passable ground (cost < 1 within ``clearance_m``), joined by ground clear within
    ``corridor_clearance_m``, at a distance in ``[goal_distance_min_m,
    goal_distance_max_m]``, the start heading within 45 degrees of the goal's bearing;
    with ``task_family="crossing"`` they are ``crossing_distance_m`` apart and the straight
    segment between them crosses ``crossing_min_sand_m`` of sand (else impassable
    ground); with ``"hazard"`` they are as far apart, the start faces the goal and the
    segment runs over ``hazard_min_trap_m`` of drift sand under the centre line and both
    wheel tracks at once, not steeply downhill; for both, hybrid A* planning as the
    navigator does (its steering reserve, map-edge band and clearance, reverse legs
    allowed) reaches the goal on the ground truth from every pose of
    :func:`~marstta.envs.tasks.perturbed_starts`
    (:mod:`marstta.envs.tasks`). A generated terrain that holds no task of the family is
    replaced by a new draw (at most ``MAX_TERRAIN_DRAWS`` terrains). ``env.task`` (a
    :class:`~marstta.envs.tasks.Task`) says what the episode's segment crosses.
    The rover settles for ``settle_s`` (brakes on) before the first observation.

    ## Physics
    MuJoCo step ``timestep_s`` (0.02 s), ``control_dt_s`` / ``timestep_s`` steps per
    env step; heightfield at ``physics_resolution_m`` (0.05 m). The soil's forces are
    applied at every physics step; the ground under each wheel is looked up once per
    env step.

    ## Arguments
    ``MarsTTAEnv(render_mode=None, config=None, **overrides)``: ``overrides`` are
    :class:`MarsTTAConfig` field names.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 5}

    def __init__(self, render_mode: str | None = None, config: MarsTTAConfig | None = None,
                 **overrides: Any) -> None:
        utils.EzPickle.__init__(self, render_mode, config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, "
                             f"got {render_mode!r}")
        self.config = MarsTTAConfig.with_overrides(config, **overrides)
        self.render_mode = render_mode
        cfg = self.config
        self._n_sub = max(1, int(round(cfg.control_dt_s / cfg.timestep_s)))
        self._dt = self._n_sub * cfg.timestep_s
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self._dt))}
        self._scene_settings = SceneSettings(
            physics_resolution_m=cfg.physics_resolution_m, timestep_s=cfg.timestep_s,
            offscreen_size=max(1024, cfg.render_width, cfg.render_height,
                               cfg.navcam_width, cfg.navcam_height))
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        obs = {
            "state": spaces.Box(-np.inf, np.inf, (13,), np.float32),
            "goal": spaces.Box(-np.inf, np.inf, (3,), np.float32),
        }
        self._patches = {key: MapPatch.observation(key, n, cell_m)
                         for key, (n, cell_m) in cfg.map_patches.items()}
        for key, patch in self._patches.items():
            obs[key] = spaces.Box(-np.inf, np.inf, patch.shape, np.float32)
        if cfg.navcam_images:
            shape = (cfg.navcam_height, cfg.navcam_width, 3)
            obs["navcam_left"] = spaces.Box(0, 255, shape, np.uint8)
            obs["navcam_right"] = spaces.Box(0, 255, shape, np.uint8)
        self.observation_space = spaces.Dict(obs)
        self.rover = cfg.rover
        self._wheel = WheelParams(radius_m=self.rover.wheel_radius_m,
                                  width_m=self.rover.wheel_width_m)
        self._static_load = 0.0
        self.terrain: Terrain | None = None
        self._scene: Scene | None = None
        # the terrain pool: what was built for its terrains, least recently used first
        self._pool: OrderedDict[tuple, _World] = OrderedDict()
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._viewer = None
        self.planned_path: np.ndarray | None = None
        # the network (None unless "learned"), loaded once per env and kept across
        # terrains; missing weights raise here
        self._labeller = make_classifier(cfg.classifier, cfg.classifier_weights)

    # ---- terrain and scene ----------------------------------------------------------
    def _load_terrain(self, options: dict) -> bool:
        """Set the episode's terrain; True when it was generated for this reset."""
        cfg = self.config
        given = options.get("terrain")
        generated = False
        if given is not None:
            terrain = Terrain.load(given) if isinstance(given, str | Path) else given
            if not isinstance(terrain, Terrain):
                raise ValueError(f"options['terrain'] must be a Terrain or a path, "
                                 f"got {type(given).__name__}")
            if terrain is not self.terrain or self._scene is None:
                self._set_terrain(terrain)
        elif options.get("terrain_seed") is not None:
            self._generate_terrain(options, int(options["terrain_seed"]))
        elif self.terrain is None or cfg.new_terrain_each_reset or "difficulty" in options:
            self._generate_terrain(options)
            generated = True
        return generated

    @staticmethod
    def _check_options(options: Any) -> dict:
        """``options`` (None or a dict of :data:`RESET_OPTIONS`) as a new dict, its
        ``terrain_seed`` and ``difficulty`` checked."""
        if options is None:
            return {}
        if not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict of reset options {list(RESET_OPTIONS)}, "
                             f"got {type(options).__name__}")
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; valid are {list(RESET_OPTIONS)}")
        seed = options.get("terrain_seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                                 or seed < 0):
            raise ValueError(f"options['terrain_seed'] must be an integer >= 0, got {seed!r}")
        if "difficulty" in options:
            check_difficulty(options["difficulty"], "options['difficulty']")
        return dict(options)

    def _generate_terrain(self, options: dict, seed: int | None = None) -> None:
        """Set the generated terrain of ``seed`` (None: a new draw, or one of the terrain
        pool's); with a pool, what was built for it is kept."""
        cfg = self.config
        difficulty = options.get("difficulty", cfg.difficulty)
        if seed is None and cfg.terrain_pool:
            seed = cfg.terrain_pool_seed + int(self.np_random.integers(cfg.terrain_pool))
        elif seed is None:
            seed = int(self.np_random.integers(0, 2**31 - 1))
        key = None
        if cfg.terrain_pool:
            # everything _build_world reads
            key = (seed, difficulty, cfg.terrain_size_m, cfg.terrain_resolution_m,
                   cfg.cost_map_resolution_m, cfg.clearance_m, cfg.corridor_clearance_m,
                   cfg.goal_tolerance_m, cfg.perception, cfg.navcam_images)
            world = self._pool.get(key)
            if world is not None:
                self._pool.move_to_end(key)
                self._set_terrain(world.terrain, world)
                return
        terrain = generate_terrain(seed, cfg.terrain_size_m, cfg.terrain_resolution_m,
                                   difficulty)
        self._set_terrain(terrain)
        if key is not None:
            self._pool[key] = self._world
            while len(self._pool) > cfg.terrain_pool:
                self._pool.popitem(last=False)

    def _build_world(self, terrain: Terrain) -> _World:
        cfg = self.config
        texture = None  # class colours: cheap, enough when nothing is rendered
        navcam = cfg.perception == "navcam"
        if self.render_mode is not None or cfg.navcam_images or navcam:
            # stereo matching needs fine texture: 2 cm texels at most for the Navcam map
            fine = min(terrain.resolution, NAVCAM_TEXEL_M) if navcam else terrain.resolution
            texel = max(fine, max(terrain.size_m) / MAX_TEXTURE_SIDE)
            texture = terrain_texture(terrain, texel_size_m=texel)
        scene = build_scene(terrain, self._scene_settings, texture)
        check_model(scene.model, self.rover)
        # the ground truth, analysed once per terrain: task sampling, soil grade, and the
        # map patch unless the rover maps with its Navcam
        truth = GroundTruthMap(terrain, cfg.cost_map_resolution_m)
        labels = GridMap.from_layers(terrain.resolution, terrain.origin,
                                     **{LABEL: terrain.labels,
                                        GROUND: wheel_grounds(terrain)})
        margin = map_margin(self.rover, scene.physics_terrain.resolution)
        return _World(terrain, scene, truth, labels,
                      TaskSampler(truth.grid, cfg.clearance_m, cfg.corridor_clearance_m,
                                  grounds=labels),
                      ReferencePlan(truth.grid, self.rover, margin, cfg.goal_tolerance_m))

    def _set_terrain(self, terrain: Terrain, world: _World | None = None) -> None:
        """Make ``terrain`` the episode's (``world``: what was built for it before)."""
        cfg = self.config
        self._close_renderers()
        self._world = world if world is not None else self._build_world(terrain)
        self.terrain = terrain
        self._scene = self._world.scene
        self._truth, self._labels = self._world.truth, self._world.labels
        self._tasks = self._world.tasks
        self.model = m = self._scene.model
        self.data = mujoco.MjData(m)
        self._chassis = m.body("chassis").id
        self._wheel_bodies = np.array([m.body(f"wheel_{w}").id for w in WHEELS])
        self._drive = np.array([m.actuator(f"drive_{w}").id for w in WHEELS])
        self._steer = np.array([m.actuator(f"steer_{w}").id for w in STEERED])
        self._steer_qpos = m.jnt_qposadr[m.actuator_trnid[self._steer, 0]]
        total_mass = float(m.body_subtreemass[self._chassis])
        self._static_load = total_mass * MARS_GRAVITY / len(WHEELS)
        self._soil = WheelSoil(m, WHEELS, self._wheel, GROUNDS, self._static_load)
        self._collisions = CollisionCounter(
            m, self._scene.hfield_geom, np.array([m.geom(f"wheel_{w}").id for w in WHEELS]),
            np.array([m.geom("chassis_box").id, m.geom("mast").id]),
            cfg.impact_load_factor * self._static_load, cfg.collision_debounce_s,
            IMPACT_FACE_DEG)
        self._spin_cmd = np.zeros(len(WHEELS))
        t = self._scene.physics_terrain
        margin = self.map_margin_m
        self._map_lo = np.array(t.origin) + margin
        self._map_hi = np.array(t.origin) + np.array(t.size_m) - margin
        if cfg.perception == "navcam":
            side = cfg.navcam_map_px
            oracle = "points" if cfg.classifier == "oracle" else None
            params = NavcamMapperParams(navcam=NavcamParams(side, side), oracle_labels=oracle,
                                        stereo=StereoParams(max_range_m=cfg.navcam_range_m),
                                        rover_clearance_m=self.rover.body_radius_m
                                        + BODY_MARGIN_M)
            self.perception = NavcamMap(self.model, self.data, terrain, params, self._labeller)
        else:
            self.perception = self._truth

    def _draw_task(self, redraw_terrain: bool, options: dict) -> Task:
        """A task of the configured family from ``self.np_random``; a ``crossing`` or
        ``hazard`` task is kept only when the world's :class:`ReferencePlan` reaches its
        goal from every perturbed start. A terrain generated for this reset that holds no
        such task is replaced by a new one (at most :data:`MAX_TERRAIN_DRAWS` in all) when
        ``redraw_terrain``; the ``ValueError`` of the last names its terrain."""
        draws = 1
        while True:
            try:
                return self._sample_task()
            except ValueError as exc:
                if not redraw_terrain or draws == MAX_TERRAIN_DRAWS:
                    t = self.terrain
                    which = ("a given terrain" if t.seed is None else
                             f"the terrain of seed {t.seed}, {t.params.get('difficulty')}")
                    raise ValueError(f"{exc} ({which}, {t.size_m[0]:.4g} x {t.size_m[1]:.4g} m)"
                                     ) from None
            draws += 1
            self._generate_terrain(options)

    def _sample_task(self) -> Task:
        cfg = self.config
        if cfg.task_family == "any":
            return self._tasks.sample(self.np_random,
                                      (cfg.goal_distance_min_m, cfg.goal_distance_max_m),
                                      cfg.edge_margin_m)
        return self._tasks.sample(self.np_random, cfg.crossing_distance_m, cfg.edge_margin_m,
                                  cfg.task_family, cfg.crossing_min_sand_m,
                                  feasible=self._world.reference,
                                  min_trap_m=cfg.hazard_min_trap_m, track_m=self.rover.track_m)

    def _place(self, start: np.ndarray) -> None:
        m, d, t = self.model, self.data, self._scene.physics_terrain
        x, y, yaw = (float(v) for v in start)
        lo = np.array(t.origin) + t.resolution
        hi = np.array(t.origin) + np.array(t.size_m) - t.resolution
        c, s = math.cos(yaw), math.sin(yaw)
        wheels = self.rover.wheel_xy() @ np.array([[c, s], [-s, c]]) + [x, y]
        if (wheels < lo).any() or (wheels > hi).any():
            raise ValueError(f"start ({x:.3g}, {y:.3g}) puts the rover off the map")
        ground = float(np.max(t.height_at(np.vstack([wheels, [x, y]]))))
        mujoco.mj_resetData(m, d)
        d.qpos[:3] = [x, y, ground + self.rover.ride_height_m + 0.03]
        d.qpos[3:7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        self._soil.reset()
        self._soil.clear(d)
        mujoco.mj_forward(m, d)
        self._spin_cmd = np.zeros(len(WHEELS))
        self._wheel_classes, self._wheel_grounds = self._ground_under_wheels(d)
        self._soil.set_ground(self._wheel_grounds, self._spin_cmd)
        settle = int(round(self.config.settle_s / m.opt.timestep))
        if settle:
            mujoco.mj_step(m, d, settle)

    # ---- gym API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = self._check_options(options)
        generated = self._load_terrain(options)
        self._check_digest(options.get("terrain_sha256"))
        start = self._given_point(options, "start", "(x, y, yaw)", 3)
        goal = self._given_point(options, "goal", "(x, y)", 2)
        path = options.get("path")
        self.planned_path = None if path is None else self._check_path(path)
        given = start is not None or goal is not None
        if start is None or goal is None:
            drawn = self._draw_task(redraw_terrain=generated, options=options)
            start = drawn.start if start is None else start
            goal = drawn.goal if goal is None else goal
        if given:
            sand, blocked = self._tasks.segment(start[:2], goal)
            trap = self._tasks.trap_run(start[:2], goal, self.rover.track_m)
            drawn = Task(start, goal, "given", float(sand[0]), float(blocked[0]), float(trap[0]))
        self.goal = goal
        self.task = drawn
        self._place(start)
        # drawn after the task in every mode, so a seed gives the same task whatever the map
        self.perception.reset(np.random.default_rng(int(self.np_random.integers(0, 2**31 - 1))))
        self._steps = 0
        self._collisions.reset()
        self._distance = 0.0
        self._sim_time = 0.0
        self._last_xy = self.data.xpos[self._chassis, :2].copy()
        self._goal_dist = float(np.hypot(*(goal - self._last_xy)))
        self._window = EntrapmentWindow(max(1, int(round(self.config.entrapment_window_s
                                                         / self._dt))))
        self._spin = 0.0
        self._curvature = 0.0
        self._last_obs = self._observation(*_euler(self.data.xmat[self._chassis]))
        info = self._info(False, False, False, False)
        if self.render_mode == "human":
            self.render()
        return self._last_obs, info

    @property
    def terrain_sha256(self) -> str:
        """:func:`terrain_sha256` of the episode's terrain."""
        return terrain_sha256(self.terrain)

    def _check_digest(self, expected: Any) -> None:
        """``ValueError`` unless ``expected`` (None: not checked) is the
        :attr:`terrain_sha256` of the terrain just loaded."""
        if expected is None:
            return
        if not isinstance(expected, str) or len(expected) != 64 or \
                set(expected) - set("0123456789abcdef"):
            raise ValueError(f"options['terrain_sha256'] must be a 64-digit hex SHA-256, "
                             f"got {expected!r}")
        if expected != self.terrain_sha256:
            t = self.terrain
            which = ("the given terrain" if t.seed is None else
                     f"the terrain of seed {t.seed} ({t.params.get('difficulty')})")
            raise ValueError(f"terrain digest mismatch: {which} hashes to "
                             f"{self.terrain_sha256[:16]}..., the task expects "
                             f"{expected[:16]}...: this code or these env settings generate "
                             f"another terrain than the one the task was frozen on")

    def _given_point(self, options: dict, key: str, form: str, size: int) -> np.ndarray | None:
        """``options[key]``: None when unset, else ``size`` finite numbers ``form``
        (metres, radians) whose x, y lie where the rover's centre may be, ``map_margin_m``
        inside the terrain (nearer the edge the episode would end ``left_map``)."""
        value = options.get(key)
        if value is None:
            return None
        name = f"options[{key!r}]"
        p = float_array(name, value)
        if p.shape != (size,) or not np.isfinite(p).all():
            raise ValueError(f"{name} must be finite {form}, got {value!r}")
        lo, hi = self._map_lo, self._map_hi
        if (p[:2] < lo).any() or (p[:2] > hi).any():
            t = self._scene.physics_terrain
            (x0, y0), (sx, sy) = t.origin, t.size_m
            raise ValueError(
                f"{name} ({p[0]:.4g}, {p[1]:.4g}) is off the map: the rover's centre must lie "
                f"in x [{lo[0]:.4g}, {hi[0]:.4g}], y [{lo[1]:.4g}, {hi[1]:.4g}] m, the "
                f"terrain's extent x [{x0:.4g}, {x0 + sx:.4g}], y [{y0:.4g}, {y0 + sy:.4g}] m "
                f"less the map margin of {self.map_margin_m:.3g} m")
        return p

    @staticmethod
    def _check_path(path: Any) -> np.ndarray:
        p = float_array("path", path)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2 or not np.isfinite(p).all():
            raise ValueError(f"path must be a finite (K >= 2, 2) array of x, y, got {p.shape}")
        return p

    def set_planned_path(self, path: np.ndarray | None) -> None:
        """Draw ``path`` ((K, 2) world x, y) in ``rgb_array`` frames; None removes it."""
        self.planned_path = None if path is None else self._check_path(path)

    def drive_torque_nm(self) -> np.ndarray:
        """(6,) torque of each wheel's drive now (N m), in ``WHEELS`` order."""
        return self.data.actuator_force[self._drive].copy()

    def steering_rad(self) -> tuple[np.ndarray, np.ndarray]:
        """(4,) steering angle of each ``STEERED`` wheel now and (4,) its command (rad)."""
        return self.data.qpos[self._steer_qpos].copy(), self.data.ctrl[self._steer].copy()

    def rover_pose(self) -> np.ndarray:
        """The chassis pose now: (3,) world x, y (m) and yaw (rad)."""
        _, _, yaw = _euler(self.data.xmat[self._chassis])
        x, y = self.data.xpos[self._chassis, :2]
        return np.array([x, y, yaw])

    def step(self, action):
        a = float_array("action", action).reshape(-1)
        if a.shape != (2,) or not np.isfinite(a).all():
            raise ValueError(f"action must be 2 finite numbers, got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        cfg, m, d = self.config, self.model, self.data
        rover = self.rover
        speed = a[0] * rover.max_speed_mps
        curvature = self._curvature = rover.curvature(a[1] * rover.max_steer_rad)
        steer, v_wheel = wheel_commands(speed, curvature, rover)
        self._spin_cmd = v_wheel / rover.wheel_radius_m
        self._wheel_classes, self._wheel_grounds = self._ground_under_wheels(d)
        self._soil.set_ground(self._wheel_grounds, self._spin_cmd)
        d.ctrl[self._drive] = self._spin_cmd
        d.ctrl[self._steer] = steer
        unstable = False
        try:
            with np.errstate(all="ignore"):
                for _ in range(self._n_sub):
                    mujoco.mj_step1(m, d)
                    self._soil.apply(d)
                    mujoco.mj_step2(m, d)
        except mujoco.FatalError:
            unstable = True
        # MuJoCo resets a diverged state itself and counts the warning
        unstable = unstable or d.warning.number[_DIVERGENCE_WARNINGS].any()
        if unstable:
            info = self._info(False, False, False, False)
            info["sim_unstable"] = True
            return {k: v.copy() for k, v in self._last_obs.items()}, 0.0, False, True, info
        self._sim_time += self._dt
        self._steps += 1
        if self._steps % cfg.navcam_map_every == 0:
            self.perception.update()
        xy = d.xpos[self._chassis, :2].copy()
        moved = float(np.hypot(*(xy - self._last_xy)))
        self._distance += moved
        self._last_xy = xy
        new_collisions = self._collisions.update(d, self._sim_time)
        roll, pitch, yaw = _euler(d.xmat[self._chassis])
        rolled = (abs(roll) > math.radians(cfg.roll_limit_deg)
                  or abs(pitch) > math.radians(cfg.pitch_limit_deg))
        self._spin = self._soil.spin_ratio(self._spin_cmd)
        self._window.push(moved, abs(a[0]), self._spin)
        entrapped = self._window.trapped(cfg.entrapment_progress_m, cfg.entrapment_min_throttle,
                                         cfg.entrapment_min_spin)
        dist = float(np.hypot(*(self.goal - xy)))
        success = dist <= cfg.goal_tolerance_m
        w = cfg.reward
        reward = (w.progress_per_m * (self._goal_dist - dist) - w.time_per_s * self._dt
                  - w.collision * new_collisions - w.rollover * rolled
                  - w.entrapment * entrapped + w.success * success)
        self._goal_dist = dist
        off_map = not self._on_map(xy)
        terminated = bool(success or rolled or entrapped)
        if not off_map:
            self._last_obs = self._observation(roll, pitch, yaw)
        else:  # the patch would leave the map: keep the last one, as a fresh copy
            self._last_obs = {k: v.copy() for k, v in self._last_obs.items()}
        info = self._info(success, rolled, entrapped, False)
        if self.render_mode == "human":
            self.render()
        return self._last_obs, float(reward), terminated, bool(off_map and not terminated), info

    # ---- physics helpers --------------------------------------------------------------
    def _ground_under_wheels(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(class id, ground id) under each wheel's hub (soil off the map)."""
        xy = d.xpos[self._wheel_bodies, :2]
        return (layer_values(self._labels, LABEL, xy, 0),
                layer_values(self._labels, GROUND, xy, 0).astype(np.int64))

    def _driven(self) -> np.ndarray:
        return np.abs(self._spin_cmd) > BRAKED_SPIN_RADPS

    @property
    def map_margin_m(self) -> float:
        """The rover's centre must stay this far (m) inside the terrain's edge, or the
        episode ends ``left_map`` (:func:`map_margin`)."""
        return map_margin(self.rover, self._scene.physics_terrain.resolution)

    def _on_map(self, xy: np.ndarray) -> bool:
        lo, hi = self._map_lo, self._map_hi
        return bool(lo[0] <= xy[0] <= hi[0] and lo[1] <= xy[1] <= hi[1])

    # ---- observation and info ---------------------------------------------------------
    def _observation(self, roll: float, pitch: float, yaw: float) -> dict[str, np.ndarray]:
        """The observation now; ``roll``, ``pitch``, ``yaw`` (rad) the chassis attitude."""
        d, cfg = self.data, self.config
        pos = d.xpos[self._chassis]
        rot = d.xmat[self._chassis].reshape(3, 3)
        lin = rot.T @ d.qvel[0:3]
        ang = d.qvel[3:6]  # the free joint's angular velocity is in the body frame
        state = np.array([pos[0], pos[1], pos[2], roll, pitch, math.sin(yaw), math.cos(yaw),
                          *lin, *ang], dtype=np.float32)
        c, s = math.cos(yaw), math.sin(yaw)
        rel = self.goal - pos[:2]
        goal = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1],
                         math.hypot(*rel)], dtype=np.float32)
        obs = {"state": state, "goal": goal}
        for key, patch in self._patches.items():
            obs[key] = patch.cut(self.perception.grid, pos[0], pos[1], yaw, self._truth.grid)
        if cfg.navcam_images:
            left, right = self.navcam_images()
            obs["navcam_left"], obs["navcam_right"] = left, right
        return obs

    def _info(self, success: bool, rolled: bool, entrapped: bool, unstable: bool) -> dict:
        driven = self._driven()
        slip = self._soil.slip
        sinkage = self._soil.sinkage_m
        return {
            "is_success": bool(success),
            "collisions": int(self._collisions.count),
            "rolled_over": bool(rolled),
            "entrapped": bool(entrapped),
            "sim_unstable": bool(unstable),
            "sinkage": float(sinkage.mean()),
            "sinkage_per_wheel": sinkage,
            "slip": float(slip[driven].mean()) if driven.any() else 0.0,
            "slip_per_wheel": slip,
            "spin_ratio": self._spin,
            "curvature_command": float(self._curvature),
            "distance_driven": float(self._distance),
            "sim_time": float(self._sim_time),
            "goal_distance": float(self._goal_dist),
            "wheel_classes": np.array(self._wheel_classes),
            "wheel_grounds": np.array(self._wheel_grounds),
        }

    # ---- rendering --------------------------------------------------------------------
    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (height, width)
        if key not in self._renderers:
            rendering.require_offscreen()
            self._renderers[key] = mujoco.Renderer(self.model, height, width)
        return self._renderers[key]

    def navcam_images(self) -> tuple[np.ndarray, np.ndarray]:
        """The Navcam stereo pair, two uint8 (H, W, 3) images (left, right)."""
        cfg = self.config
        r = self._renderer(cfg.navcam_width, cfg.navcam_height)
        out = []
        for cam in ("navcam_left", "navcam_right"):
            r.update_scene(self.data, cam)
            out.append(r.render().copy())
        return out[0], out[1]

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        if self._scene is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "human":
            return self._render_human()
        cfg = self.config
        r = self._renderer(cfg.render_width, cfg.render_height)
        r.update_scene(self.data, "chase")
        if self.planned_path is not None:
            self._draw_path(r.scene)
        if self.render_mode == "depth_array":
            r.enable_depth_rendering()
            frame = r.render().copy()
            r.disable_depth_rendering()
            return frame
        return r.render().copy()

    def _draw_path(self, scene: mujoco.MjvScene) -> None:
        p = self.planned_path
        z = self._truth.grid.sample(ELEVATION, p, fill=0.0) + 0.05
        pts = np.column_stack([p, z])
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            if scene.ngeom >= scene.maxgeom:
                break
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                                np.zeros(9), np.array([0.1, 0.9, 0.2, 1.0], np.float32))
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.03, a, b)
            scene.ngeom += 1

    def _render_human(self) -> None:
        if self._viewer is None:
            if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
                raise RuntimeError("render_mode='human' needs a display (DISPLAY is not set); "
                                   "use render_mode='rgb_array' on headless machines")
            import mujoco.viewer

            self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
        self._viewer.sync()

    def _close_renderers(self) -> None:
        perception = getattr(self, "perception", None)
        if perception is not None:
            perception.close()
            self.perception = None
        for r in self._renderers.values():
            r.close()
        self._renderers = {}
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def close(self) -> None:
        self._close_renderers()
        super().close()

    @property
    def ground_truth(self) -> GroundTruthMap:
        """The privileged analysed terrain of the episode (for scoring and baselines)."""
        return self._truth

    def config_dict(self) -> dict:
        """The configuration as a plain dict (for logs)."""
        return asdict(self.config)
