"""The nine S5Mars terrain classes, defined once for the whole project.

The ids follow the order in which the paper (Table 1) lists the classes. Every
module that reads or writes labels imports them from here.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class TerrainClass(IntEnum):
    """S5Mars class ids (paper Table 1)."""

    SOIL = 0
    BEDROCK = 1
    ROCK = 2
    ROVER = 3
    SKY = 4
    RIDGE = 5
    TRACE = 6
    SAND = 7
    HOLE = 8


#: Number of S5Mars classes.
NUM_CLASSES: int = len(TerrainClass)

#: Label value for "no label" in integer label arrays (uint8).
UNKNOWN_LABEL: int = 255

#: Lower-case class names indexed by id.
CLASS_NAMES: tuple[str, ...] = tuple(c.name.lower() for c in TerrainClass)

#: Display colours (RGB, 0-255) indexed by id, for legends and overlays.
CLASS_COLORS: np.ndarray = np.array(
    [
        (196, 140, 86),  # soil: yellow-brown
        (46, 160, 67),  # bedrock: green, as in the paper's Figure 5(b)
        (90, 60, 50),  # rock: dark brown
        (220, 220, 220),  # rover
        (120, 170, 230),  # sky
        (150, 60, 160),  # ridge
        (240, 200, 40),  # trace
        (245, 225, 160),  # sand
        (30, 30, 30),  # hole
    ],
    dtype=np.uint8,
)


def check_labels(labels: np.ndarray, *, name: str = "labels", allow_unknown: bool = True) -> None:
    """Raise ``ValueError`` if ``labels`` holds an id that is not an S5Mars class.

    ``UNKNOWN_LABEL`` (255) is accepted when ``allow_unknown`` is true.
    """
    labels = np.asarray(labels)
    if labels.dtype.kind not in "iu":
        raise ValueError(f"{name} must be an integer array, got dtype {labels.dtype}")
    if labels.size == 0:
        return
    ok = (labels >= 0) & (labels < NUM_CLASSES)
    if allow_unknown:
        ok |= labels == UNKNOWN_LABEL
    if not ok.all():
        bad = np.unique(labels[~ok])[:5].tolist()
        raise ValueError(f"{name} holds unknown class ids {bad}; "
                         f"valid ids are 0..{NUM_CLASSES - 1}")
