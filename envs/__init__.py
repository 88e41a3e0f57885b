"""The simulator and what it renders: terrains, the MuJoCo scene and rover, terramechanics,
Navcam rendering, ``MarsTTA-v0`` and its task sampling. The only package that imports
MuJoCo."""

from . import rendering as rendering  # first: picks the GL backend before mujoco loads
from .config import MarsTTAConfig as MarsTTAConfig
from .config import RewardWeights as RewardWeights
from .mars_env import MarsTTAEnv as MarsTTAEnv
from .navcam import NavcamFrame as NavcamFrame
from .navcam import NavcamParams as NavcamParams
from .navcam import NavcamRenderer as NavcamRenderer
from .navcam import rig_from_model as rig_from_model
from .navcam_labels import pixel_labels as pixel_labels
from .navcam_mapper import NavcamMapper as NavcamMapper
from .navcam_mapper import NavcamMapperParams as NavcamMapperParams
from .scene import SceneSettings as SceneSettings
from .scene import build_scene as build_scene
from .soils import CLASS_GROUND as CLASS_GROUND
from .soils import GROUNDS as GROUNDS
from .soils import SAND_KINDS as SAND_KINDS
from .soils import Soil as Soil
from .terrain import DIFFICULTIES as DIFFICULTIES
from .terrain import FORMAT_VERSION as FORMAT_VERSION
from .terrain import Terrain as Terrain
from .terrain import TerrainParams as TerrainParams
from .terrain import TextureParams as TextureParams
from .terrain import class_fractions as class_fractions
from .terrain import generate_terrain as generate_terrain
from .terrain import terrain_texture as terrain_texture
from .terramechanics import WheelParams as WheelParams
