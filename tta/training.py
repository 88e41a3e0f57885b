"""Training of the terrain segmentation network on the rendered Navcam data set.

:func:`train` fits :class:`marstta.tta.segmentation.SegNet` to the shards of
``scripts/make_navcam_dataset.py`` (:func:`load_split`) with AdamW, a linear warm-up
and a cosine learning-rate decay (:func:`learning_rate`). The loss
(:func:`training_loss`) is pixel cross-entropy weighted by inverse square-root class
frequency plus ``jaccard_weight`` times a soft Jaccard loss (one minus the
differentiable IoU of the softmax, averaged over the classes in the batch), which
optimises the eq. 18 score itself and does not let a class of 0.03 % of the pixels
vanish in the mean (255 ignored by both). Augmentation (:func:`augment`, paper section
4.1 plus colour jitter): random resize by ``scale``, random crop of ``crop_px``
(padded with ignored pixels when the image is smaller; a ``focus_fraction`` of the
crops is placed over a pixel of a class drawn uniformly from the classes of the
training set, so that rare classes are seen as often as common ones), horizontal
mirror, brightness, contrast, saturation and per-channel gain. Every ``val_every``
steps the validation mIoU (eq. 18) is logged (``log.jsonl``: step, loss, lr, val mIoU,
per-class IoU, elapsed time) and the best network is saved as ``best.pt`` /
``best.json``; ``state.pt`` (network, optimiser, step and random states) is written
every ``checkpoint_every`` steps, and ``resume`` continues from it. ``init`` fine-tunes
a saved network (same architecture and classes) with a fresh optimiser and schedule;
``best.json`` then holds the record of the network it started from, and the data
set's ``dataset.json`` settings, so the chain of runs can be rebuilt
(:func:`reproduce_commands`). One seed gives the same run.

torch is imported by this module; :mod:`marstta.tta` does not import it.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 (torch's own convention)
from tqdm import tqdm

from marstta.core.classes import NUM_CLASSES, UNKNOWN_LABEL
from marstta.core.validation import non_negative, unit_interval

from .classifier import class_iou, confusion_matrix, mean_iou
from .segmentation import SegNet, SegNetConfig, load_model, normalise, save_model

#: ``scripts/make_navcam_dataset.py`` flag of each data set setting (``dataset.json`` key).
DATASET_FLAGS = {"size": "size", "terrain_size_m": "terrain-size", "seed": "seed",
                 "smooth_sand": "smooth-sand"}

#: Largest class weight (rare classes), relative to a mean pixel weight of 1.
MAX_CLASS_WEIGHT = 10.0


@dataclass(frozen=True)
class TrainParams:
    """Optimisation and augmentation settings (ranges (min, max) sampled uniformly)."""

    steps: int = 3000
    batch: int = 8
    crop_px: int = 256
    lr: float = 3e-3
    weight_decay: float = 1e-4
    warmup_steps: int = 100
    class_weight_power: float = 0.5  #: weight ~ frequency ** -power
    jaccard_weight: float = 1.0  #: weight of the soft Jaccard loss next to cross-entropy
    focus_fraction: float = 0.5  #: share of crops placed over a drawn class
    scale: tuple[float, float] = (0.7, 1.5)  #: resize factor
    mirror: float = 0.5  #: probability of a left-right flip
    brightness: float = 0.25  #: gain in [1 - b, 1 + b]
    contrast: float = 0.25
    saturation: float = 0.3
    channel_gain: float = 0.06  #: per-channel gain in [1 - g, 1 + g]
    val_every: int = 250
    checkpoint_every: int = 100
    seed: int = 0
    init: str | None = None  #: weights (.pt beside its .json) to start from
    model: SegNetConfig = field(default_factory=SegNetConfig)

    def __post_init__(self) -> None:
        for name in ("steps", "batch", "crop_px", "val_every", "checkpoint_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if self.crop_px % 16:
            raise ValueError(f"crop_px must be a multiple of 16, got {self.crop_px}")
        unit_interval("focus_fraction", self.focus_fraction)
        non_negative("jaccard_weight", self.jaccard_weight)
        if not 0.0 < self.scale[0] <= self.scale[1]:
            raise ValueError(f"scale must be 0 < min <= max, got {self.scale}")


def shard_paths(folder: str | Path, split: str = "*") -> list[Path]:
    """Sorted finished shards ``<split>_<seed>.npz`` of ``folder`` (``"*"``: every
    split), leaving out the temporary files of a shard being written."""
    paths = sorted(Path(folder).glob(f"{split}_*.npz"))
    return [p for p in paths if not p.name.endswith(".tmp.npz")]


def dataset_settings(folder: str | Path) -> dict:
    """The ``dataset.json`` settings of a data set folder and the folder itself
    (``{"folder": ...}`` alone for a folder without one)."""
    path = Path(folder) / "dataset.json"
    try:
        settings = json.loads(path.read_text()) if path.is_file() else {}
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path} is corrupt: {exc}") from None
    if not isinstance(settings, dict):
        raise ValueError(f"{path} does not hold a settings object")
    return {"folder": Path(folder).as_posix(), **settings}


def start_network(model: SegNet, weights: str | Path) -> dict:
    """Load the tensors of ``weights`` into ``model`` and return the saved network's
    record; ``ValueError`` when its architecture or classes differ from ``model``'s."""
    init, record = load_model(weights)
    if init.config != model.config:
        raise ValueError(f"{weights} was trained with {init.config}, not {model.config}; "
                         "fine-tuning needs the same architecture and classes")
    model.load_state_dict(init.state_dict())
    return record


def load_split(folder: str | Path, split: str) -> tuple[np.ndarray, np.ndarray]:
    """All ``split`` shards of ``folder``: images uint8 (N, H, W, 3), labels uint8
    (N, H, W). Raises ``ValueError`` when there is none."""
    paths = shard_paths(folder, split)
    if not paths:
        raise ValueError(f"no {split} shards ({split}_*.npz) in {folder}")
    images, labels = [], []
    for p in paths:
        with np.load(p) as z:
            images.append(z["images"])
            labels.append(z["labels"])
    return np.concatenate(images), np.concatenate(labels)


def class_weights(labels: np.ndarray, power: float) -> np.ndarray:
    """float32 (NUM_CLASSES,) loss weights ~ frequency**-power (0 for absent classes),
    scaled to a mean pixel weight of 1 and capped at :data:`MAX_CLASS_WEIGHT`."""
    counts = np.bincount(labels.ravel(), minlength=256)[:NUM_CLASSES].astype(np.float64)
    freq = counts / max(counts.sum(), 1.0)
    w = np.where(counts > 0, np.maximum(freq, 1e-12) ** -power, 0.0)
    w /= max((w * freq).sum(), 1e-12)
    return np.minimum(w, MAX_CLASS_WEIGHT).astype(np.float32)


def augment(image: np.ndarray, label: np.ndarray, p: TrainParams,
            rng: np.random.Generator,
            anchor: tuple[int, int] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """One augmented crop: float (3, crop, crop) RGB in [0, 1] and int64 (crop, crop);
    the crop holds the pixel ``anchor`` (row, col) of ``image`` when one is given."""
    x = torch.from_numpy(image).permute(2, 0, 1)[None].float() / 255.0
    y = torch.from_numpy(label)[None, None].float()
    h, w = image.shape[:2]
    s = rng.uniform(*p.scale)
    size = (max(16, round(h * s)), max(16, round(w * s)))
    x = F.interpolate(x, size=size, mode="bilinear", align_corners=False, antialias=s < 1)
    y = F.interpolate(y, size=size, mode="nearest")
    c = p.crop_px
    ph, pw = max(0, c - size[0]), max(0, c - size[1])
    if ph or pw:
        x = F.pad(x, (0, pw, 0, ph), value=0.0)
        y = F.pad(y, (0, pw, 0, ph), value=float(UNKNOWN_LABEL))
    # "nearest" resizing gives output pixel i the input pixel floor(i * h / size[0]):
    # the first output pixel showing input row a is ceil(a * size[0] / h)
    at = (None, None) if anchor is None else (math.ceil(anchor[0] * size[0] / h),
                                              math.ceil(anchor[1] * size[1] / w))
    r0 = _crop_start(x.shape[-2], c, at[0], rng)
    c0 = _crop_start(x.shape[-1], c, at[1], rng)
    x, y = x[0, :, r0:r0 + c, c0:c0 + c], y[0, 0, r0:r0 + c, c0:c0 + c]
    if rng.random() < p.mirror:
        x, y = x.flip(-1), y.flip(-1)
    # colour jitter: brightness, contrast about the mean, saturation about the grey
    x = x * (1.0 + rng.uniform(-1, 1) * p.brightness)
    mean = x.mean()
    x = mean + (x - mean) * (1.0 + rng.uniform(-1, 1) * p.contrast)
    grey = x.mean(dim=0, keepdim=True)
    x = grey + (x - grey) * (1.0 + rng.uniform(-1, 1) * p.saturation)
    gain = 1.0 + rng.uniform(-1, 1, 3) * p.channel_gain
    x = x * torch.tensor(gain, dtype=torch.float32).view(3, 1, 1)
    return x.clamp(0.0, 1.0), y.long()


def _crop_start(size: int, crop: int, anchor: int | None, rng: np.random.Generator) -> int:
    """First index of a ``crop``-long window of ``size`` (>= crop) holding the index
    ``anchor`` (None: any window), drawn uniformly."""
    lo, hi = 0, size - crop
    if anchor is not None:
        a = min(anchor, size - 1)
        lo, hi = max(lo, a - crop + 1), min(hi, a)
    return int(rng.integers(lo, hi + 1))


def images_by_class(labels: np.ndarray) -> dict[int, np.ndarray]:
    """For each class of ``labels`` uint8 (N, H, W): int64 indices of the images
    holding it."""
    present = np.zeros((len(labels), NUM_CLASSES), bool)
    for i, lab in enumerate(labels):
        present[i] = np.bincount(lab.ravel(), minlength=256)[:NUM_CLASSES] > 0
    return {c: np.flatnonzero(present[:, c]) for c in range(NUM_CLASSES) if present[:, c].any()}


def draw_sample(labels: np.ndarray, by_class: dict[int, np.ndarray], p: TrainParams,
                rng: np.random.Generator) -> tuple[int, tuple[int, int] | None]:
    """An image index and a crop anchor: with probability ``p.focus_fraction`` a random
    pixel of a class drawn uniformly from ``by_class`` (of :func:`images_by_class`) in
    an image holding it, else a uniform image and no anchor."""
    if rng.random() >= p.focus_fraction:
        return int(rng.integers(0, len(labels))), None
    classes = sorted(by_class)
    cls = classes[int(rng.integers(0, len(classes)))]
    i = int(rng.choice(by_class[cls]))
    pixels = np.flatnonzero(labels[i] == cls)
    r, col = divmod(int(rng.choice(pixels)), labels.shape[2])
    return i, (r, col)


def batch(images: np.ndarray, labels: np.ndarray, by_class: dict[int, np.ndarray],
          p: TrainParams, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """A training batch: normalised float (B, 3, crop, crop), int64 (B, crop, crop)."""
    samples = [draw_sample(labels, by_class, p, rng) for _ in range(p.batch)]
    xs, ys = zip(*(augment(images[i], labels[i], p, rng, anchor) for i, anchor in samples),
                 strict=True)
    x = torch.stack(xs) * 255.0
    return normalise(x, p.model), torch.stack(ys)


def soft_jaccard_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean over the classes in ``target`` of 1 - soft IoU of the softmax of ``logits``
    (B, C, H, W) and the one-hot ``target`` (B, H, W) int64, ``UNKNOWN_LABEL`` pixels
    left out; sums over the whole batch (eq. 18 with probabilities for counts)."""
    valid = target != UNKNOWN_LABEL
    prob = logits.softmax(1).permute(1, 0, 2, 3)[:, valid]  # (C, P)
    truth = target[valid]
    classes = truth.unique()
    if len(classes) == 0:
        return logits.sum() * 0.0
    prob = prob[classes]
    onehot = (truth[None] == classes[:, None]).to(prob.dtype)
    inter = (prob * onehot).sum(1)
    union = prob.sum(1) + onehot.sum(1) - inter
    return (1.0 - inter / union).mean()


def training_loss(logits: torch.Tensor, target: torch.Tensor, weights: torch.Tensor,
                  p: TrainParams) -> torch.Tensor:
    """The minimised loss of logits (B, C, H, W) against int64 ``target`` (B, H, W):
    cross-entropy with class ``weights`` (C,) plus ``p.jaccard_weight`` times
    :func:`soft_jaccard_loss`."""
    loss = F.cross_entropy(logits, target, weight=weights, ignore_index=UNKNOWN_LABEL)
    if p.jaccard_weight:
        loss = loss + p.jaccard_weight * soft_jaccard_loss(logits, target)
    return loss


def learning_rate(step: int, p: TrainParams) -> float:
    """Linear warm-up to ``lr``, then cosine decay to 0 at ``steps``."""
    if step < p.warmup_steps:
        return p.lr * (step + 1) / p.warmup_steps
    t = (step - p.warmup_steps) / max(1, p.steps - p.warmup_steps)
    return 0.5 * p.lr * (1.0 + math.cos(math.pi * min(t, 1.0)))


def predict(model: SegNet, images: np.ndarray, chunk: int = 8) -> np.ndarray:
    """uint8 (N, H, W) arg-max classes of uint8 (N, H, W, 3) images (H, W multiples of
    16), classes outside ``model.config.trained_classes`` excluded."""
    was_training = model.training
    model.eval()
    mask = torch.full((NUM_CLASSES, 1, 1), float("-inf"))
    mask[list(model.config.trained_classes)] = 0.0
    out = np.empty(images.shape[:3], np.uint8)
    with torch.inference_mode():
        for i in range(0, len(images), chunk):
            x = torch.from_numpy(images[i:i + chunk]).permute(0, 3, 1, 2)
            out[i:i + chunk] = (model(normalise(x, model.config)) + mask).argmax(1).numpy()
    model.train(was_training)
    return out


def evaluate(model: SegNet, images: np.ndarray, labels: np.ndarray) -> tuple[float, list]:
    """Eq. 18 mIoU over the classes present, and per-class IoU (None where undefined)."""
    conf = confusion_matrix(labels, predict(model, images))
    iou = class_iou(conf)
    return mean_iou(conf), [None if not np.isfinite(v) else round(float(v), 4) for v in iou]


def train(train_set: tuple[np.ndarray, np.ndarray], val_set: tuple[np.ndarray, np.ndarray],
          out: str | Path, p: TrainParams, resume: bool = False,
          time_limit_s: float | None = None, stop_step: int | None = None,
          progress: bool = True, data: dict | None = None) -> list[dict]:
    """Train to ``p.steps`` (or until ``time_limit_s`` seconds or step ``stop_step``,
    to go on later with ``resume``), from the network ``p.init`` when one is given,
    writing the log and checkpoints in ``out``; ``data`` (e.g. :func:`dataset_settings`)
    goes into ``best.json``. Returns the log records of this call (one per validation
    and at the end, each with the mean training loss since the previous record)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    images, labels = train_set
    by_class = images_by_class(labels)
    present = tuple(sorted(by_class))
    config = SegNetConfig(**{**asdict(p.model), "trained_classes": present})
    p = TrainParams(**{**{f: getattr(p, f) for f in p.__dataclass_fields__}, "model": config})
    torch.manual_seed(p.seed)
    torch.use_deterministic_algorithms(True, warn_only=True)
    rng = np.random.default_rng(p.seed)
    model = SegNet(config)
    init_record = start_network(model, p.init) if p.init else None
    model = model.to(memory_format=torch.channels_last)  # faster CPU convolutions
    opt = torch.optim.AdamW(model.parameters(), lr=p.lr, weight_decay=p.weight_decay)
    weights = torch.from_numpy(class_weights(labels, p.class_weight_power))
    step, best, elapsed0 = 0, -1.0, 0.0
    state_path = out / "state.pt"
    if resume and state_path.exists():
        state = torch.load(state_path, map_location="cpu", weights_only=True)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        step, best, elapsed0 = int(state["step"]), float(state["best"]), float(state["elapsed"])
        rng.bit_generator.state = json.loads(state["rng"])
        torch.set_rng_state(state["torch_rng"])
    start = time.perf_counter()
    log_path = out / "log.jsonl"
    records: list[dict] = []
    losses: list[float] = []

    def save_state() -> None:
        torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "step": step,
                    "best": best, "elapsed": elapsed0 + time.perf_counter() - start,
                    "rng": json.dumps(rng.bit_generator.state),
                    "torch_rng": torch.get_rng_state()}, state_path.with_suffix(".tmp"))
        state_path.with_suffix(".tmp").replace(state_path)

    def record(val: bool) -> None:
        nonlocal best
        rec = {"step": step, "loss": float(np.mean(losses)) if losses else None,
               "lr": learning_rate(step - 1, p),
               "elapsed_s": round(elapsed0 + time.perf_counter() - start, 1)}
        if val:
            rec["val_miou"], rec["val_iou"] = evaluate(model, *val_set)
            if rec["val_miou"] > best:
                best = rec["val_miou"]
                save_model(model, out / "best.pt", {
                    "step": step, "val_miou": best, "train": _jsonable(asdict(p)),
                    **({"data": data} if data else {}),
                    **({"init_record": init_record} if init_record else {})})
        losses.clear()
        records.append(rec)
        with log_path.open("a") as f:
            f.write(json.dumps(rec) + "\n")

    model.train()
    bar = tqdm(total=p.steps, initial=step, desc="train", unit="step", disable=not progress)
    last = p.steps if stop_step is None else min(p.steps, stop_step)
    while step < last:
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            break
        for g in opt.param_groups:
            g["lr"] = learning_rate(step, p)
        x, y = batch(images, labels, by_class, p, rng)
        loss = training_loss(model(x.contiguous(memory_format=torch.channels_last)), y,
                             weights, p)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        step += 1
        losses.append(loss.item())
        bar.update(1)
        bar.set_postfix(loss=f"{loss.item():.3f}", best=f"{best:.3f}")
        if step % p.val_every == 0:
            record(val=True)
        if step % p.checkpoint_every == 0:
            save_state()
    bar.close()
    if losses:
        record(val=True)
    save_state()
    return records


def _jsonable(d: dict) -> dict:
    """``d`` as JSON reads it back (tuples as lists)."""
    return json.loads(json.dumps(d, default=list))


def reproduce_commands(record: dict, run: str, data_fallback: dict,
                       dataset_defaults: dict) -> list[str]:
    """Shell lines that rebuild the network of ``record`` (training run folder ``run``):
    its data set and training, after those of the network it was fine-tuned from;
    ``data_fallback`` stands for a record without data set settings, and a setting equal
    to its ``dataset_defaults`` entry (keys of :data:`DATASET_FLAGS`) is left out."""
    train = record.get("train", {})
    init = train.get("init")
    lines = reproduce_commands(record.get("init_record", {}), Path(init).parent.as_posix(),
                               {"folder": "DATA", "terrains": "N", "images": "N"},
                               dataset_defaults) if init else []
    data = record.get("data") or data_fallback
    folder = data.get("folder", "DATA")
    extra = "".join(f" --{flag} {data[key]}" for key, flag in DATASET_FLAGS.items()
                    if key in data and data[key] != dataset_defaults.get(key))
    lines.append(f"python scripts/make_navcam_dataset.py {folder} --terrains "
                 f"{data.get('terrains', 'N')} --images {data.get('images', 'N')}{extra}")
    lines.append(f"python scripts/train_classifier.py {folder} --out {run} "
                 f"--steps {train.get('steps', 'N')} --batch {train.get('batch', 'B')} "
                 f"--crop {train.get('crop_px', 'C')} --lr {train.get('lr', 'LR')} "
                 f"--jaccard {train.get('jaccard_weight', 0.0)} "
                 f"--focus {train.get('focus_fraction', 0.0)}"
                 + (f" --init {init}" if init else "") + " --threads 1  # --resume goes on")
    return lines
