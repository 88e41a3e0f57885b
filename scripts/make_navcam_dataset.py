"""Render the Navcam segmentation data set: left images with per-pixel class masks.

The command line of :func:`marstta.envs.navcam_dataset.make_dataset`, whose module
describes the terrains, poses, appearance draws, splits and shards. Existing shards are
kept, so an interrupted run resumes; a run with other settings than the folder's (the
number of terrains aside) is refused.

    python scripts/make_navcam_dataset.py [data/navcam] [--terrains 80] [--images 25]
                                          [--smooth-sand 0.3] [--workers 2]
"""

from __future__ import annotations

import argparse
import time

from marstta.envs.navcam_dataset import (
    FIRST_SEED,
    DatasetFolderError,
    DatasetParams,
    make_dataset,
)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default="data/navcam", help="output folder")
    ap.add_argument("--terrains", type=int, default=80)
    ap.add_argument("--images", type=int, default=25, help="images per terrain")
    ap.add_argument("--size", type=int, default=DatasetParams.image_px,
                    help="image side (pixels)")
    ap.add_argument("--terrain-size", type=float, default=DatasetParams.terrain_size_m,
                    help="terrain side (m)")
    ap.add_argument("--seed", type=int, default=FIRST_SEED, help="seed of terrain 0")
    ap.add_argument("--smooth-sand", type=float, default=DatasetParams.smooth_sand_fraction,
                    help="share of terrains whose sand has no dunes or ripples")
    ap.add_argument("--workers", type=int, default=1, help="terrains rendered at once")
    args = ap.parse_args(argv)
    if args.terrains < 1 or args.images < 1 or args.workers < 1:
        raise SystemExit("--terrains, --images and --workers must be >= 1")
    p = DatasetParams(image_px=args.size, terrain_size_m=args.terrain_size,
                      smooth_sand_fraction=args.smooth_sand)
    start = time.perf_counter()
    try:
        make_dataset(args.out, p, args.terrains, args.images, seed=args.seed,
                     workers=args.workers)
    except DatasetFolderError as exc:
        raise SystemExit(str(exc)) from None
    print(f"{args.terrains} terrains x {args.images} images in {args.out} "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
