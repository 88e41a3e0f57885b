"""What every layer shares: the S5Mars class ids, input validation, the grid map and its
world<->cell convention, and the rover spec. Imports nothing else of MarsTTA."""

from .classes import CLASS_COLORS, CLASS_NAMES, NUM_CLASSES, UNKNOWN_LABEL, TerrainClass
from .grid import GridMap, cell_to_world, world_to_cell
from .rover import RoverSpec

__all__ = ["CLASS_COLORS", "CLASS_NAMES", "NUM_CLASSES", "UNKNOWN_LABEL", "GridMap",
           "RoverSpec", "TerrainClass", "cell_to_world", "world_to_cell"]
