"""Train the terrain segmentation network on the rendered Navcam data set.

Command line over :func:`marstta.tta.training.train` (loss, augmentation, log and
checkpoints described there): reads the train and val shards of
``scripts/make_navcam_dataset.py`` from ``data`` and writes the run to ``--out``;
``--resume`` continues from its ``state.pt``, ``--init WEIGHTS`` fine-tunes a saved
network. One seed gives the same run.

    python scripts/train_classifier.py [data/navcam] [--out data/runs/classifier]
        [--steps 3000] [--minutes 40] [--threads 2] [--resume] [--init WEIGHTS]
"""

from __future__ import annotations

import argparse
import json

import torch

from marstta.tta.training import TrainParams, dataset_settings, load_split, train


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data", nargs="?", default="data/navcam")
    ap.add_argument("--out", default="data/runs/classifier", help="run folder (log, checkpoints)")
    ap.add_argument("--steps", type=int, default=TrainParams.steps)
    ap.add_argument("--batch", type=int, default=TrainParams.batch)
    ap.add_argument("--crop", type=int, default=TrainParams.crop_px)
    ap.add_argument("--lr", type=float, default=TrainParams.lr)
    ap.add_argument("--jaccard", type=float, default=TrainParams.jaccard_weight,
                    help="weight of the soft Jaccard loss (0: cross-entropy only)")
    ap.add_argument("--focus", type=float, default=TrainParams.focus_fraction,
                    help="share of crops placed over a pixel of a drawn class")
    ap.add_argument("--seed", type=int, default=TrainParams.seed)
    ap.add_argument("--minutes", type=float, default=None, help="wall-clock limit")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--until", type=int, default=None, help="stop after this step")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--init", default=None, help="fine-tune this saved network (.pt)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    p = TrainParams(steps=args.steps, batch=args.batch, crop_px=args.crop, lr=args.lr,
                    jaccard_weight=args.jaccard, focus_fraction=args.focus, seed=args.seed,
                    init=args.init)
    train_set, val_set = load_split(args.data, "train"), load_split(args.data, "val")
    print(f"train {len(train_set[0])} images, val {len(val_set[0])} images")
    recs = train(train_set, val_set, args.out, p, resume=args.resume,
                 time_limit_s=None if args.minutes is None else args.minutes * 60.0,
                 stop_step=args.until, data=dataset_settings(args.data))
    if recs:
        print(json.dumps(recs[-1]))


if __name__ == "__main__":
    main()
