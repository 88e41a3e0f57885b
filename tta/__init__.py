"""TTA-GEP terrain traversability analysis (paper sections 3.1-3.3).

Point cloud -> grid map -> terrain features -> GEP cost, each a plain function over
numpy arrays.
"""

from marstta.core.classes import CLASS_COLORS, CLASS_NAMES, NUM_CLASSES, UNKNOWN_LABEL, TerrainClass
from marstta.core.grid import GridMap, cell_to_world, world_to_cell

from .classifier import (
    CLASSIFIER_MODES,
    LearnedClassifier,
    TerrainClassifier,
    class_iou,
    confusion_matrix,
    make_classifier,
    mean_iou,
)
from .cost import MAX_PASSABLE_COST, add_gep_cost, gep_cost
from .features import TerrainFeatures, add_terrain_features, terrain_features, window_range
from .fusion import SPREAD, FusionParams, FusionUpdate, MapFusion
from .idw import IDWParams, idw_fill
from .mapping import cloud_to_grid_map
from .params import TTAParams
from .pointcloud import CloudFilterParams, project_to_grid, ransac_ground_filter, voxel_downsample

__all__ = [
    "CLASSIFIER_MODES",
    "LearnedClassifier",
    "TerrainClassifier",
    "class_iou",
    "confusion_matrix",
    "make_classifier",
    "mean_iou",
    "CLASS_COLORS",
    "CLASS_NAMES",
    "CloudFilterParams",
    "FusionParams",
    "FusionUpdate",
    "MapFusion",
    "SPREAD",
    "IDWParams",
    "MAX_PASSABLE_COST",
    "NUM_CLASSES",
    "UNKNOWN_LABEL",
    "GridMap",
    "TTAParams",
    "TerrainClass",
    "TerrainFeatures",
    "add_gep_cost",
    "add_terrain_features",
    "cell_to_world",
    "cloud_to_grid_map",
    "gep_cost",
    "idw_fill",
    "project_to_grid",
    "ransac_ground_filter",
    "terrain_features",
    "voxel_downsample",
    "window_range",
    "world_to_cell",
]
