"""Write the Navcam mapping pictures (Figure 5 and 6 analogs, image and disparity).

Maps a terrain preset from the Navcam (a panorama of 8 headings at the map centre
by default; labels from the ground truth, or from the learned terrain classifier with
``--classifier learned``) and writes ``navcam_stereo.png``, ``navcam_map.png`` and
``navcam_cost.png`` into the output folder (default ``docs/img``).

    python scripts/navcam_figures.py [--preset medium] [--size 1024] [--out docs/img]
                                     [--classifier oracle|learned]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from marstta.envs import Terrain
from marstta.tta import make_classifier
from marstta.viz.navcam_figures import write_navcam_figures

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="medium", help="name under assets/terrains/")
    ap.add_argument("--size", type=int, default=1024, help="Navcam image side (pixels)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--classifier", choices=("oracle", "learned"), default="oracle",
                    help="where the map's labels come from")
    args = ap.parse_args()
    terrain = Terrain.load(ROOT / "assets" / "terrains" / f"{args.preset}.npz")
    labeller = make_classifier(args.classifier)
    for path in write_navcam_figures(args.out, terrain, size=args.size, labeller=labeller):
        print(path)


if __name__ == "__main__":
    main()
