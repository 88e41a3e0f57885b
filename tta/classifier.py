"""The terrain classifier interface (paper section 3.2) and its scores (eq. 18).

A :class:`TerrainClassifier` maps a Navcam RGB image, uint8 (H, W, 3), to one S5Mars
class id per pixel, uint8 (H, W); the Navcam mapper carries each point's label from
its pixel (u, v) into the grid by the section 3.2 rule
(:meth:`marstta.envs.navcam_mapper.NavcamMapper.update` takes it as ``labeller``).
:func:`make_classifier` builds one for a mode of :data:`CLASSIFIER_MODES`:

* ``"learned"``: :class:`LearnedClassifier`, the shipped segmentation network
  (:mod:`marstta.tta.segmentation`, torch imported only then);
* ``"oracle"``: no classifier (None): the labels are the ground truth, given by the
  Navcam mapper's own oracle (``NavcamMapperParams(oracle_labels="pixels")`` labels
  every pixel exactly, ``"points"`` labels each point by the terrain under it);
* ``"none"``: no classifier (None) and no oracle: geometry only, points unlabelled.

The scores are numpy only: :func:`confusion_matrix`, :func:`class_iou` and
:func:`mean_iou`, the paper's eq. 18.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from marstta.core.classes import NUM_CLASSES, UNKNOWN_LABEL

if TYPE_CHECKING:
    from .segmentation import SegNet

#: Classifier modes: the network, the ground truth, geometry only.
CLASSIFIER_MODES = ("learned", "oracle", "none")
#: Name of the shipped weights in ``assets/`` (``.pt`` and ``.json``).
DEFAULT_WEIGHTS = "terrain_classifier"
#: Input sides of the network are padded to a multiple of this (its total stride).
_STRIDE = 16


@runtime_checkable
class TerrainClassifier(Protocol):
    """Per-pixel terrain classes of an RGB image: uint8 (H, W, 3) -> uint8 (H, W)."""

    def __call__(self, rgb: np.ndarray) -> np.ndarray: ...


def check_rgb(rgb: np.ndarray) -> np.ndarray:
    """``rgb`` as a uint8 (H, W, 3) array with H, W >= 16, else ``ValueError``."""
    a = np.asarray(rgb)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"rgb must be a uint8 (H, W, 3) image, got {a.dtype} {a.shape}")
    if min(a.shape[:2]) < 16:
        raise ValueError(f"rgb must be at least 16 x 16 pixels, got {a.shape[:2]}")
    return a


def default_weights() -> Path:
    """Path of the shipped network weights (``.pt``; its ``.json`` lies beside it)."""
    from marstta.assets import asset_path

    return asset_path(f"{DEFAULT_WEIGHTS}.pt")


class LearnedClassifier:
    """The segmentation network as a :class:`TerrainClassifier`.

    ``weights``: a ``.pt`` file with its ``.json`` (default: the shipped ones); a
    missing or corrupt pair raises ``ValueError``. An image whose shorter side is
    ``k`` times the network's ``work_px`` (k rounded, at least 1) is area-averaged by
    ``k`` first, run, and each resulting label covers its k x k pixels, so a 512 x 512
    Navcam frame costs one 256 x 256 pass. With ``mirror`` (the default) the scores are
    the mean of the image's and of its left-right mirror's (mirrored back), which
    makes the labels of a mirrored image the mirrored labels and costs a second pass.
    Classes absent from the training data are never predicted. ``threads`` sets
    torch's intra-op threads (None: leave).
    """

    def __init__(self, weights: str | Path | None = None, threads: int | None = None,
                 mirror: bool = True) -> None:
        try:
            import torch
        except ImportError as exc:
            raise ImportError("the learned terrain classifier needs torch: "
                              "pip install 'marstta[classifier]'") from exc

        from .segmentation import fuse_batch_norm, load_model

        if threads is not None:
            if isinstance(threads, bool) or int(threads) != threads or threads < 1:
                raise ValueError(f"threads must be a positive integer, got {threads!r}")
            torch.set_num_threads(int(threads))
        path = default_weights() if weights is None else Path(weights)
        model, self.record = load_model(path)
        self.model: SegNet = fuse_batch_norm(model)
        self.config = model.config
        self.mirror = bool(mirror)
        mask = torch.full((NUM_CLASSES, 1, 1), float("-inf"))
        mask[list(self.config.trained_classes)] = 0.0
        self._class_mask = mask

    def scores(self, rgb: np.ndarray) -> np.ndarray:
        """float32 (NUM_CLASSES, h, w) class scores of ``rgb`` at the working resolution
        (``h = H // k``, ``w = W // k``); untrained classes score -inf."""
        import torch
        import torch.nn.functional as F  # noqa: N812

        from .segmentation import normalise

        a = check_rgb(rgb)
        h, w = a.shape[:2]
        k = max(1, round(min(h, w) / self.config.work_px))
        x = torch.from_numpy(np.ascontiguousarray(a)).permute(2, 0, 1)[None]
        x = normalise(x, self.config)
        if k > 1:
            x = F.interpolate(x, size=(h // k, w // k), mode="area")
        sh, sw = x.shape[-2:]
        if self.mirror:  # the mirror is padded like the image: its scores mirror back
            x = torch.cat([x, x.flip(-1)])
        ph, pw = (-sh) % _STRIDE, (-sw) % _STRIDE
        if ph or pw:
            x = F.pad(x, (0, pw, 0, ph), mode="replicate")
        with torch.inference_mode():
            y = self.model(x)[:, :, :sh, :sw]
            y = 0.5 * (y[0] + y[1].flip(-1)) if self.mirror else y[0]
        return (y + self._class_mask).numpy()

    def __call__(self, rgb: np.ndarray) -> np.ndarray:
        """uint8 (H, W) class ids of the uint8 (H, W, 3) image ``rgb``: the arg-max at the
        working resolution, each label spread over the k x k pixels it stands for."""
        s = self.scores(rgb)
        low = s.argmax(axis=0).astype(np.uint8)
        h, w = np.asarray(rgb).shape[:2]
        if low.shape == (h, w):
            return low
        rows = np.minimum(np.arange(h) * low.shape[0] // h, low.shape[0] - 1)
        cols = np.minimum(np.arange(w) * low.shape[1] // w, low.shape[1] - 1)
        return low[rows[:, None], cols[None, :]]


def make_classifier(mode: str = "learned",
                    weights: str | Path | None = None) -> TerrainClassifier | None:
    """The classifier of ``mode`` (see :data:`CLASSIFIER_MODES`).

    ``"learned"`` gives a :class:`LearnedClassifier` of ``weights`` (default: shipped);
    ``"oracle"`` and ``"none"`` give None: with ``"oracle"`` the caller lets the Navcam
    mapper label from the ground truth (``oracle_labels="pixels"`` or ``"points"``),
    with ``"none"`` it sets no oracle and the map is geometry only.
    """
    if mode not in CLASSIFIER_MODES:
        raise ValueError(f"classifier mode must be one of {CLASSIFIER_MODES}, got {mode!r}")
    if mode == "learned":
        return LearnedClassifier(weights)
    if weights is not None:
        raise ValueError(f"weights are only used by the 'learned' mode, not {mode!r}")
    return None


# ---- scores (eq. 18) ----------------------------------------------------------------
def confusion_matrix(truth: np.ndarray, pred: np.ndarray, num_classes: int = NUM_CLASSES,
                     ignore: int = UNKNOWN_LABEL) -> np.ndarray:
    """int64 (C, C) pixel counts, row = true class, column = predicted class.

    ``truth`` and ``pred`` are integer arrays of one shape; pixels whose truth is
    ``ignore`` are left out; any other id outside 0..C-1 raises ``ValueError``.
    """
    t, p = np.asarray(truth), np.asarray(pred)
    if t.shape != p.shape:
        raise ValueError(f"truth and pred must have one shape, got {t.shape} and {p.shape}")
    if t.dtype.kind not in "iu" or p.dtype.kind not in "iu":
        raise ValueError(f"truth and pred must be integer arrays, got {t.dtype}, {p.dtype}")
    keep = t != ignore
    t, p = t[keep].astype(np.int64), p[keep].astype(np.int64)
    for name, a in (("truth", t), ("pred", p)):
        if a.size and (a.min() < 0 or a.max() >= num_classes):
            raise ValueError(f"{name} holds ids outside 0..{num_classes - 1}")
    return np.bincount(t * num_classes + p, minlength=num_classes ** 2).reshape(
        num_classes, num_classes)


def class_iou(conf: np.ndarray) -> np.ndarray:
    """float64 (C,) ``TP / (TP + FP + FN)`` per class of a confusion matrix; NaN for a
    class neither present nor predicted."""
    c = np.asarray(conf, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] != c.shape[1]:
        raise ValueError(f"conf must be a square matrix, got shape {c.shape}")
    tp = np.diag(c)
    union = c.sum(axis=0) + c.sum(axis=1) - tp
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, tp / union, np.nan)


def mean_iou(conf: np.ndarray, classes: np.ndarray | None = None) -> float:
    """Eq. 18: the mean of :func:`class_iou` over ``classes`` (ids; default: every class
    present in the truth or the prediction); a listed class that is neither cannot be
    scored and raises ``ValueError``."""
    iou = class_iou(conf)
    if classes is None:
        sel = iou[np.isfinite(iou)]
    else:
        sel = iou[np.asarray(classes, dtype=np.int64)]
        if not np.isfinite(sel).all():
            raise ValueError("a listed class is neither in the truth nor in the prediction")
    if sel.size == 0:
        raise ValueError("no class to score")
    return float(sel.mean())
