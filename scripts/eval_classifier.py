"""Score the terrain classifier on the test split: the paper's Table 2 analog.

Runs the :class:`marstta.tta.classifier.LearnedClassifier` of ``--weights`` (default:
the shipped ``assets/terrain_classifier.pt``) on every test image of the data set of
``scripts/make_navcam_dataset.py`` and reports, by eq. 18, per-class IoU and the mIoU
over the classes present in the test masks, beside the paper's HRNet on S5Mars;
classes with no pixel in any split cannot occur in the simulator's Navcam images
and are reported as such. Also the pixel accuracy and the inference time of one
512 x 512 image on one core (test images upsampled 2x, median of ``--repeats``).
Writes ``docs/classifier.md``, ``docs/img/classifier_confusion.png`` (row-normalised
confusion matrix) and ``docs/img/classifier_predictions.png`` (Figure 4 analog:
source images above, predicted masks below, ground truth last, legend);
``--heldout PATH`` also writes a few test images and masks for the test suite.

    python scripts/eval_classifier.py [data/navcam] [--weights PATH] [--run RUN] [--docs docs]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from benchmd import machine_line  # noqa: E402

from marstta.core.classes import (  # noqa: E402
    CLASS_COLORS,
    CLASS_NAMES,
    NUM_CLASSES,
    UNKNOWN_LABEL,
    TerrainClass,
)
from marstta.envs.navcam_dataset import FIRST_SEED, DatasetParams  # noqa: E402
from marstta.tta.classifier import (  # noqa: E402
    LearnedClassifier,
    class_iou,
    confusion_matrix,
    default_weights,
    mean_iou,
)
from marstta.tta.training import load_split, reproduce_commands, shard_paths  # noqa: E402

#: The paper's Table 2, HRNet column: IoU (%) on S5Mars, by class id; and its mIoU.
PAPER_HRNET_IOU = (81.47, 90.97, 14.84, 86.51, 90.53, 89.95, 75.71, 74.2, 0.0)
PAPER_HRNET_MIOU = 67.13
#: Targets of the issue on the synthetic test split.
MIOU_TARGET, ROCK_IOU_TARGET, TIME_TARGET_MS = 0.80, 0.50, 150.0
#: Prediction pictures in the Figure 4 analog.
N_PICTURES = 5
#: Defaults of ``scripts/make_navcam_dataset.py``, left out of the reproduce commands.
DATASET_DEFAULTS = {"size": DatasetParams.image_px, "terrain_size_m": DatasetParams.terrain_size_m,
                    "seed": FIRST_SEED}


def present_classes(*label_sets: np.ndarray) -> np.ndarray:
    """bool (NUM_CLASSES,): which classes have at least one pixel in any label set."""
    counts = sum(np.bincount(lab.ravel(), minlength=256)[:NUM_CLASSES] for lab in label_sets)
    return counts > 0


def time_inference(clf: LearnedClassifier, images: np.ndarray, repeats: int) -> float:
    """Median seconds of one classifier call on 2x-upsampled ``images`` (one core)."""
    torch.set_num_threads(1)
    big = np.repeat(np.repeat(images, 2, axis=1), 2, axis=2)
    clf(big[0])  # warm-up
    times = []
    for k in range(repeats):
        t = time.perf_counter()
        clf(big[k % len(big)])
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def pick_pictures(labels: np.ndarray, n: int) -> np.ndarray:
    """Indices of the ``n`` test images showing the most classes (ties: more rock)."""
    counts = np.stack([np.bincount(lab.ravel(), minlength=256)[:NUM_CLASSES] for lab in labels])
    score = (counts > 50).sum(axis=1) * 1e6 + counts[:, 2]
    return np.sort(np.argsort(-score, kind="stable")[:n])


def save_confusion(conf: np.ndarray, classes: np.ndarray, path: Path) -> None:
    """Row-normalised confusion matrix of ``classes`` (ids) as a picture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sub = conf[np.ix_(classes, classes)].astype(np.float64)
    rows = np.maximum(sub.sum(axis=1, keepdims=True), 1.0)
    norm = sub / rows
    names = [CLASS_NAMES[c] for c in classes]
    fig, ax = plt.subplots(figsize=(7.5, 6.5), constrained_layout=True)
    im = ax.imshow(norm, cmap="Blues", vmin=0.0, vmax=1.0)
    for i in range(len(classes)):
        for j in range(len(classes)):
            ax.text(j, i, f"{norm[i, j]:.2f}", ha="center", va="center", fontsize=8,
                    color="white" if norm[i, j] > 0.6 else "black")
    ax.set_xticks(range(len(classes)), names, rotation=45, ha="right")
    ax.set_yticks(range(len(classes)), names)
    ax.set_xlabel("predicted class")
    ax.set_ylabel("true class")
    ax.set_title("Confusion matrix on the test split (rows sum to 1)")
    fig.colorbar(im, ax=ax, shrink=0.8).set_label("share of the true class's pixels")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _colour(labels: np.ndarray) -> np.ndarray:
    out = np.full((*labels.shape, 3), 128, np.uint8)  # unknown: grey
    known = labels < NUM_CLASSES
    out[known] = CLASS_COLORS[labels[known]]
    return out


def save_predictions(images: np.ndarray, pred: np.ndarray, truth: np.ndarray,
                     classes: np.ndarray, path: Path) -> None:
    """Figure 4 analog: source above, predicted mask below, ground truth last."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    n = len(images)
    fig, axes = plt.subplots(3, n, figsize=(2.6 * n + 1.6, 8.2), constrained_layout=True)
    axes = axes.reshape(3, n)
    for k in range(n):
        for row, img in enumerate((images[k], _colour(pred[k]), _colour(truth[k]))):
            axes[row, k].imshow(img, interpolation="nearest")
            axes[row, k].set_xticks([])
            axes[row, k].set_yticks([])
    for row, name in enumerate(("source image", "predicted mask", "ground truth")):
        axes[row, 0].set_ylabel(name)
    handles = [Patch(facecolor=CLASS_COLORS[c] / 255.0, edgecolor="0.3", label=CLASS_NAMES[c])
               for c in classes]
    handles.append(Patch(facecolor="0.5", edgecolor="0.3", label="no label (ignored)"))
    axes[0, -1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                       frameon=False, title="class")
    fig.suptitle("Terrain classifier on test-split Navcam images (terrains never trained on)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def table(iou: np.ndarray, test_share: np.ndarray, occurs: np.ndarray) -> list[str]:
    """Markdown rows of the Table 2 analog."""
    rows = ["| class | paper HRNet on S5Mars IoU (%) | ours, synthetic test split IoU (%) "
            "| test pixels (%) |", "|---|---:|---:|---:|"]
    for c in range(NUM_CLASSES):
        if not occurs[c]:
            ours = "does not occur in the simulator"
        elif not np.isfinite(iou[c]):
            ours = "not in the test split"
        else:
            ours = f"{100 * iou[c]:.2f}"
        rows.append(f"| {CLASS_NAMES[c]} | {PAPER_HRNET_IOU[c]:.2f} | {ours} "
                    f"| {100 * test_share[c]:.2f} |")
    return rows


def pixel_fate(conf: np.ndarray, c: int) -> str:
    """Class ``c``'s IoU in ``conf`` and where most of its pixels went (the largest
    off-diagonal entry of its confusion row)."""
    iou = class_iou(conf)[c]
    row = conf[c].astype(np.float64).copy()
    total = row.sum()
    row[c] = -1.0
    other = int(np.argmax(row))
    return (f"IoU {100 * iou:.1f} %, {100 * conf[c, c] / total:.0f} % of its pixels found, "
            f"{100 * conf[c, other] / total:.0f} % taken for {CLASS_NAMES[other]}")


def weak_classes(conf: np.ndarray, iou: np.ndarray, classes: np.ndarray,
                 below: float = 0.5) -> list[str]:
    """One line per class of ``classes`` under ``below`` IoU (:func:`pixel_fate`)."""
    return [f"- {CLASS_NAMES[c]}: {pixel_fate(conf, c)}" for c in classes if iou[c] < below]


def smooth_sand_images(folder: str | Path) -> np.ndarray:
    """bool (N,) per test image (in :func:`load_split` order): whether its terrain's
    sand has no dunes or ripples (shards without the flag have dunes)."""
    flags = []
    for path in shard_paths(folder, "test"):
        with np.load(path) as z:
            smooth = bool(z["smooth_sand"]) if "smooth_sand" in z.files else False
            flags.append(np.full(len(z["labels"]), smooth))
    return np.concatenate(flags)


def sand_lines(truth: np.ndarray, pred: np.ndarray, smooth: np.ndarray) -> list[str]:
    """How sand fares on the test terrains with smooth sand and on those with dunes."""
    lines = []
    for name, images in (("no dunes or ripples", smooth), ("dunes and ripples", ~smooth)):
        conf = confusion_matrix(truth[images], pred[images])
        if conf[TerrainClass.SAND].sum() == 0:
            lines.append(f"- Sand with {name}: none in the test split.")
            continue
        lines.append(f"- Sand with {name} ({int(images.sum())} test images of such "
                     f"terrains): {pixel_fate(conf, TerrainClass.SAND)}.")
    return lines


def dataset_shape(folder: Path) -> tuple[int, int]:
    """(terrains, images per terrain) of the data set's shards."""
    shards = shard_paths(folder)
    with np.load(shards[0]) as z:
        return len(shards), int(z["labels"].shape[0])


def history(log: Path) -> list[str]:
    """Markdown lines of the validation mIoU by step from a training log, if there."""
    if not log.is_file():
        return []
    recs = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    rows = [f"| {r['step']} | {r['loss']:.3f} | {r['val_miou']:.3f} | {r['elapsed_s']:.0f} |"
            for r in recs if r.get("val_miou") is not None and r.get("loss") is not None]
    return ["Training log (`" + str(log) + "`; a run may have been resumed with a new step "
            "count, which restarts the cosine decay from that step):", "",
            "| step | mean loss | validation mIoU | elapsed (s) |", "|---:|---:|---:|---:|",
            *rows, ""]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data", nargs="?", default="data/navcam")
    ap.add_argument("--weights", default=None, help="a .pt with its .json (default: shipped)")
    ap.add_argument("--docs", default="docs")
    ap.add_argument("--repeats", type=int, default=30, help="timed 512 x 512 calls")
    ap.add_argument("--run", default="data/runs/classifier", help="training run folder")
    ap.add_argument("--heldout", default=None, help="also write held-out test images here")
    args = ap.parse_args(argv)
    docs = Path(args.docs)
    load = os.getloadavg()[0]
    torch.set_num_threads(1)
    weights = Path(args.weights) if args.weights else default_weights()
    clf = LearnedClassifier(weights, threads=1)
    images, truth = load_split(args.data, "test")
    occurs = present_classes(truth, load_split(args.data, "train")[1],
                             load_split(args.data, "val")[1])
    start = time.perf_counter()
    pred = np.stack([clf(img) for img in images])
    per_image_s = (time.perf_counter() - start) / len(images)
    conf = confusion_matrix(truth, pred)
    iou = class_iou(conf)
    in_test = np.flatnonzero(conf.sum(axis=1) > 0)
    miou = mean_iou(conf, in_test)
    known = truth != UNKNOWN_LABEL
    accuracy = float((pred[known] == truth[known]).mean())
    share = conf.sum(axis=1) / max(conf.sum(), 1)
    t512 = time_inference(clf, images, args.repeats)
    single = LearnedClassifier(weights, threads=1, mirror=False)
    single_miou = mean_iou(confusion_matrix(truth, np.stack([single(i) for i in images])),
                           in_test)
    single_t512 = time_inference(single, images, args.repeats)

    save_confusion(conf, in_test, docs / "img" / "classifier_confusion.png")
    pics = pick_pictures(truth, N_PICTURES)
    save_predictions(images[pics], pred[pics], truth[pics], np.flatnonzero(occurs),
                     docs / "img" / "classifier_predictions.png")
    if args.heldout:
        held = pick_pictures(truth, 4)
        Path(args.heldout).parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(args.heldout, images=images[held], labels=truth[held])

    rec = clf.record
    absent = [CLASS_NAMES[c] for c in range(NUM_CLASSES) if not occurs[c]]
    train = rec.get("train", {})
    rock = iou[2]
    n_terrains, n_images = dataset_shape(Path(args.data))
    weak = weak_classes(conf, iou, in_test)
    data, run = Path(args.data).as_posix(), Path(args.run).as_posix()
    lines = [
        "# Terrain classifier (paper section 3.2, Table 2 analog)",
        "",
        "Semantic segmentation of Navcam images into the nine S5Mars classes by the shipped",
        f"network `{weights.name}` ({sum(p.numel() for p in clf.model.parameters()):,} "
        f"parameters, {weights.stat().st_size / 1e6:.1f} MB; config and training record in "
        f"`{weights.with_suffix('.json').name}`), trained only on the simulator's own",
        "rendered images (`scripts/make_navcam_dataset.py`): S5Mars cannot be downloaded here.",
        "Train, validation and test splits hold different terrains (split by seed).",
        "",
        "Reproduce (data set, training, this page):",
        "",
        "```",
        *reproduce_commands(rec, run, {"folder": data, "terrains": n_terrains,
                                       "images": n_images}, DATASET_DEFAULTS),
        f"cp {run}/best.pt assets/terrain_classifier.pt",
        f"cp {run}/best.json assets/terrain_classifier.json",
        f"python scripts/eval_classifier.py {data} --run {run} "
        "--heldout tests/tta/navcam_heldout.npz",
        "```",
        "",
        *(["The network was fine-tuned from the one of the first training run, so both data",
           "sets are built. A data set's shards without smooth sand are the same arrays",
           "whatever the `--smooth-sand` share, because that draw has its own random stream.",
           "So those shards of the first set can be linked into the second instead of",
           "rendered twice.", ""] if train.get("init") else []),
        f"Test split: {len(images)} images of {images.shape[2]} x {images.shape[1]} pixels; "
        f"IoU by eq. 18, `TP / (TP + FP + FN)` over all test pixels, 255 (no label) ignored.",
        f"mIoU is the mean over the C = {len(in_test)} classes present in the test masks.",
        "",
        *table(iou, share, occurs),
        f"| **mIoU** | {PAPER_HRNET_MIOU:.2f} (C = 9) | **{100 * miou:.2f}** "
        f"(C = {len(in_test)}) | |",
        "",
        f"- Pixel accuracy {100 * accuracy:.2f} %. Targets: mIoU >= {MIOU_TARGET:.2f} "
        f"({'met' if miou >= MIOU_TARGET else 'missed'}: {miou:.3f}), rock IoU >= "
        f"{ROCK_IOU_TARGET:.2f} ({'met' if rock >= ROCK_IOU_TARGET else 'missed'}: "
        f"{rock:.3f}).",
        f"- Inference of one 512 x 512 image on one core: {1000 * t512:.0f} ms median of "
        f"{args.repeats} (target {TIME_TARGET_MS:.0f} ms: "
        f"{'met' if 1000 * t512 <= TIME_TARGET_MS else 'missed'}); the network runs at "
        f"{clf.config.work_px} px (the 512 image area-averaged 2x, each label covering "
        f"2 x 2 pixels) on the image and on its mirror, their scores averaged; "
        f"{1000 * per_image_s:.0f} ms per 256 x 256 test image. One pass without the "
        f"mirror: mIoU {single_miou:.3f}, {1000 * single_t512:.0f} ms per 512 x 512 image.",
        *sand_lines(truth, pred, smooth_sand_images(args.data)),
        f"- Training record: best validation mIoU {rec.get('val_miou', float('nan')):.3f} at "
        f"step {rec.get('step')} of {train.get('steps')} (batch {train.get('batch')}, "
        f"{train.get('crop_px')} px crops); the log of loss and validation mIoU is "
        f"`{run}/log.jsonl`."
        + (f" It was fine-tuned from `{train['init']}` (best validation mIoU "
           f"{rec.get('init_record', {}).get('val_miou', float('nan')):.3f} at step "
           f"{rec.get('init_record', {}).get('step')} on its own data set)."
           if train.get("init") else ""),
        f"- Machine: {machine_line()}; load average {load:.2f} when this evaluation began "
        "(the CPUs were shared, times are upper bounds).",
        f"- Classes with no pixel in any split ({', '.join(absent) or 'none'}) cannot occur in "
        "the simulator's Navcam images and are never predicted"
        + (" (the mast Navcams do not see the rover's body)." if not occurs[3] else "."),
        "",
        "![Confusion matrix](img/classifier_confusion.png)",
        "",
        "Figure 4 analog: source images above, predicted masks below, ground truth last.",
        "",
        "![Predictions](img/classifier_predictions.png)",
        "",
        *(["Classes under 50 % IoU, and where their pixels went:", "", *weak, ""] if weak
          else ["Every class present scores at least 50 % IoU.", ""]),
        *history(Path(args.run) / "log.jsonl"),
        "The numbers are on the simulator's own images, whose classes differ in colour and",
        "texture statistics by construction; they say the network fits this simulator, not",
        "how it would do on real Navcam images (the paper's S5Mars numbers are in the",
        "second column for comparison only).",
    ]
    out = docs / "classifier.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    first = next(i for i, line in enumerate(lines) if line.startswith("| class"))
    print("\n".join(lines[first:first + NUM_CLASSES + 8]))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
