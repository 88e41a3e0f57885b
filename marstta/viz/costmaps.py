"""Cost-map pictures: the TTA-GEP colour map and the Figure 6 side-by-side comparison."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def cost_colormap():
    """Green (0) -> yellow -> orange (just below 1), red for impassable (1), grey unknown."""
    from matplotlib.colors import LinearSegmentedColormap

    cmap = LinearSegmentedColormap.from_list(
        "tta_gep", [(0.0, "#1a9641"), (0.5, "#ffffbf"), (1.0, "#fdae61")])
    return cmap.with_extremes(over="#d7191c", bad="#808080")


def save_cost_comparison(
    geometry_cost: np.ndarray,
    gep: np.ndarray,
    resolution: float,
    path: Path,
    title: str = "",
) -> Path:
    """Side-by-side picture of two (rows, cols) cost maps in [0, 1] (1 drawn red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = gep.shape
    extent = (0.0, cols * resolution, 0.0, rows * resolution)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.6), constrained_layout=True)
    cmap = cost_colormap()
    below_one = float(np.nextafter(np.float32(1.0), np.float32(0.0)))
    for ax, cost, name in zip(
        axes, (geometry_cost, gep),
        ("(a) geometry only", "(b) TTA-GEP: geometry + terrain classes"), strict=True,
    ):
        im = ax.imshow(cost, origin="lower", extent=extent, cmap=cmap, vmin=0.0, vmax=below_one,
                       interpolation="nearest")
        blocked = float(np.mean(cost >= 1.0)) * 100.0
        ax.set_title(f"{name}\nimpassable: {blocked:.1f}% of the map")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    cbar = fig.colorbar(im, ax=axes, shrink=0.85, extend="max")
    cbar.set_label("traversability cost (red = 1, impassable)")
    if title:
        fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
