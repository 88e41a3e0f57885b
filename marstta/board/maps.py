"""The maps of the board: each task's terrain regenerated from its record (no physics),
drawn as PNGs (the TTA-GEP cost; classes over hillshaded elevation), its reference path,
and the Navcam map an episode ended with.

A record names its terrain (``terrain``: seed, difficulty, SHA-256, written by
:class:`marstta.bench.trace.EpisodeTrace`) and its ``env_config`` (size, resolution, cost
map resolution), so :func:`marstta.envs.generate_terrain` rebuilds it and
:class:`marstta.envs.perception.GroundTruthMap` analyses it as the env did.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from marstta.bench.episode import reference_path
from marstta.bench.trace import UNKNOWN_COST_CODE, terrain_digest, unpack_uint8
from marstta.core.classes import CLASS_COLORS, UNKNOWN_LABEL
from marstta.core.grid import COST
from marstta.viz.costmaps import cost_colormap
from marstta.viz.terrain_preview import preview_image

#: Colour (RGB, 0-255) of unlabelled cells in a perceived class map.
_UNKNOWN_RGB = (128, 128, 128)


@dataclass(frozen=True)
class TaskMap:
    """A task's map images (file names under the site's ``maps/``), their world extent
    ``[x0, x1, y0, y1]`` (m), the reference path ((N, 2) or None) and a ``note`` (why
    something is missing or doubtful; empty when all is well)."""

    cost_png: str | None
    classes_png: str | None
    extent: list[float] | None
    reference: list[list[float]] | None
    note: str


def _save_rgb(rgb: np.ndarray, path: Path) -> None:
    """Write a (rows, cols, 3 or 4) image in [0, 1] whose row 0 is the lowest y."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.imsave(path, np.ascontiguousarray(np.flipud(rgb)))


def cost_rgb(cost: np.ndarray) -> np.ndarray:
    """RGBA (rows, cols, 4) of a cost map in [0, 1] (NaN unknown) in the TTA-GEP colours."""
    below_one = float(np.nextafter(np.float32(1.0), np.float32(0.0)))
    masked = np.ma.masked_invalid(np.asarray(cost, dtype=np.float64))
    return cost_colormap()(masked / below_one)


def task_map(record: dict[str, Any], out_dir: Path, name: str) -> TaskMap:
    """Regenerate the terrain of ``record`` and write ``<name>_cost.png`` and
    ``<name>_classes.png`` into ``out_dir``; a record that does not name its terrain
    gets a :class:`TaskMap` without images, its ``note`` saying why."""
    from marstta.envs import generate_terrain
    from marstta.envs.perception import GroundTruthMap

    named, cfg = record.get("terrain"), record.get("env_config")
    if not isinstance(named, dict) or not isinstance(cfg, dict):
        return TaskMap(None, None, None, None,
                       "The record does not name its terrain (it predates the board's "
                       "record fields), so no map is drawn.")
    if named.get("seed") is None:
        return TaskMap(None, None, None, None,
                       "The episode ran on a terrain it was given, not a generated one: "
                       "the record has no seed to regenerate it from, so no map is drawn.")
    try:
        terrain = generate_terrain(int(named["seed"]), cfg["terrain_size_m"],
                                   cfg["terrain_resolution_m"],
                                   named.get("difficulty") or record["spec"]["difficulty"])
        truth = GroundTruthMap(terrain, cfg["cost_map_resolution_m"])
    except (KeyError, TypeError, ValueError) as exc:  # a record of other code, or damaged
        return TaskMap(None, None, None, None,
                       f"The terrain could not be regenerated from the record "
                       f"({type(exc).__name__}: {exc}), so no map is drawn.")
    note = ""
    if named.get("sha256") and terrain_digest(terrain) != named["sha256"]:
        note = ("The regenerated terrain differs from the episode's (the terrain generator "
                "changed since the record was written): the map is not the one driven.")
    grid = truth.grid
    out_dir.mkdir(parents=True, exist_ok=True)
    _save_rgb(cost_rgb(grid[COST]), out_dir / f"{name}_cost.png")
    coarse = terrain.resample(grid.resolution) if terrain.resolution < grid.resolution \
        else terrain
    _save_rgb(preview_image(coarse), out_dir / f"{name}_classes.png")
    x0, y0 = grid.origin
    w, h = grid.size_m
    ref = None
    if record.get("start") is not None and record.get("goal") is not None:
        poses = reference_path(grid, np.asarray(record["start"]), np.asarray(record["goal"]))
        ref = None if poses is None else np.round(poses[:, :2], 3).tolist()
    return TaskMap(f"{name}_cost.png", f"{name}_classes.png", [x0, x0 + w, y0, y0 + h], ref,
                   note)


def perceived_pngs(stored: dict[str, Any], out_dir: Path, name: str
                   ) -> tuple[dict[str, str], list[float]]:
    """Write the perceived map of a record (``perceived_map``, see
    :mod:`marstta.bench.trace`) as ``<name>_cost.png`` (and ``<name>_classes.png`` when
    it has labels); returns ``({"cost": file, "classes": file}, extent)``. ``ValueError``
    when the stored map is damaged."""
    try:
        shape = (int(stored["shape"][0]), int(stored["shape"][1]))
        res, (x0, y0) = float(stored["resolution"]), stored["origin"]
        code = unpack_uint8(stored["cost"], shape)
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise ValueError(f"damaged perceived_map: {exc}") from None
    cost = np.where(code == UNKNOWN_COST_CODE, np.nan, code / 254.0)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"cost": f"{name}_cost.png"}
    _save_rgb(cost_rgb(cost), out_dir / files["cost"])
    if stored.get("label"):
        labels = unpack_uint8(stored["label"], shape)
        colours = np.vstack([CLASS_COLORS, np.zeros((256 - len(CLASS_COLORS), 3), np.uint8)])
        colours[UNKNOWN_LABEL] = _UNKNOWN_RGB
        files["classes"] = f"{name}_classes.png"
        _save_rgb(colours[labels] / 255.0, out_dir / files["classes"])
    return files, [x0, x0 + shape[1] * res, y0, y0 + shape[0] * res]
