"""Regenerate the preset terrains shipped in ``assets/terrains/``.

    .venv/bin/python scripts/make_terrain_presets.py [--png]

Each preset is 24 m x 24 m at 0.05 m (480 x 480 cells, the physics resolution the
MuJoCo scene uses), float32 heights in a compressed ``.npz``; ``--png`` also writes a
preview picture next to each.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from marstta.envs import generate_terrain
from marstta.viz.terrain_preview import save_preview

OUT = Path(__file__).resolve().parent.parent / "assets" / "terrains"
#: name -> (seed, difficulty)
PRESETS = {"easy": (1, "easy"), "medium": (2, "medium"), "hard": (3, "hard"),
           "sand_field": (4, "sand_field")}
SIZE_M, RESOLUTION_M = 24.0, 0.05


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--png", action="store_true", help="also write previews")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    for name, (seed, difficulty) in PRESETS.items():
        t = generate_terrain(seed, size_m=SIZE_M, resolution=RESOLUTION_M, difficulty=difficulty)
        path = OUT / f"{name}.npz"
        t.save(path)
        shares = ", ".join(f"{k} {100 * v:.1f}%" for k, v in t.class_fractions().items() if v)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB): {shares}")
        if args.png:
            print(f"wrote {save_preview(t, OUT / f'{name}.png')}")


if __name__ == "__main__":
    main()
