"""The terrain segmentation network (torch) and its safe weight files.

:class:`SegNet` is a compact U-Net with DeepLabv3+-style context, small enough for
one CPU core: a stride-2 stem (1/2), three stride-2 encoder stages (1/4, 1/8, 1/16)
of 3x3 convolutions (plain ones: on the CPU they run many times faster per
multiply than depthwise ones), dilated residual blocks and a global-pooling branch
at 1/16 for context, and a decoder that upsamples bilinearly and fuses each encoder
skip by a 1x1 convolution (the skips carry the spatial detail), ending in logits
of the nine S5Mars classes at 1/2, upsampled to the input.

Weights are two files: ``<name>.pt`` a ``state_dict`` of tensors read with
``torch.load(..., weights_only=True)`` (no pickled code runs), and ``<name>.json`` the
:class:`SegNetConfig` plus the training record. :func:`load_model` raises
``ValueError`` naming the file for a missing, unreadable or mismatched pair.

torch is imported by this module; :mod:`marstta.tta` does not import it.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import torch
import torch.nn.functional as F  # noqa: N812 (torch's own convention)
from torch import nn

from marstta.core.classes import NUM_CLASSES

#: Batch-norm momentum of every block.
_BN_MOMENTUM = 0.05


@dataclass(frozen=True)
class SegNetConfig:
    """Architecture and input convention of :class:`SegNet`.

    ``channels`` widths of the stem and the three encoder stages; ``dilations`` of
    the context blocks at 1/8; ``num_classes`` output logits; ``mean`` and ``std``
    per-channel normalisation of RGB in [0, 1]; ``work_px`` the image side the
    network was trained at: larger images are block-downsampled by the integer
    factor that brings their shorter side closest to it (:mod:`marstta.tta.classifier`);
    ``trained_classes`` ids the training data held (the others are never predicted).
    """

    channels: tuple[int, int, int, int] = (16, 32, 64, 128)
    dilations: tuple[int, ...] = (2, 4)
    num_classes: int = NUM_CLASSES
    mean: tuple[float, float, float] = (0.5, 0.4, 0.3)
    std: tuple[float, float, float] = (0.2, 0.2, 0.2)
    work_px: int = 256
    trained_classes: tuple[int, ...] = tuple(range(NUM_CLASSES))

    def __post_init__(self) -> None:
        for name in ("channels", "dilations", "mean", "std", "trained_classes"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if len(self.channels) != 4 or any(int(c) != c or c < 1 for c in self.channels):
            raise ValueError(f"channels must be 4 positive integers, got {self.channels}")
        if any(int(d) != d or d < 1 for d in self.dilations):
            raise ValueError(f"dilations must be positive integers, got {self.dilations}")
        if self.num_classes != NUM_CLASSES:
            raise ValueError(f"num_classes must be {NUM_CLASSES}, got {self.num_classes}")
        if len(self.mean) != 3 or len(self.std) != 3 or min(self.std) <= 0:
            raise ValueError("mean and std need 3 entries, std > 0")
        if int(self.work_px) != self.work_px or self.work_px < 16:
            raise ValueError(f"work_px must be an integer >= 16, got {self.work_px}")
        if not self.trained_classes or any(not 0 <= c < NUM_CLASSES
                                           for c in self.trained_classes):
            raise ValueError(f"trained_classes must be ids in 0..{NUM_CLASSES - 1}")

    @classmethod
    def from_dict(cls, d: dict) -> SegNetConfig:
        """The config of a JSON dict; unknown or badly typed keys raise ``ValueError``."""
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown SegNetConfig keys {sorted(unknown)}")
        try:
            return cls(**d)
        except TypeError as exc:
            raise ValueError(f"bad SegNetConfig: {exc}") from None


class _ConvBN(nn.Sequential):
    """3x3 (or 1x1) convolution, batch norm, ReLU."""

    def __init__(self, cin: int, cout: int, kernel: int = 3, stride: int = 1,
                 dilation: int = 1) -> None:
        pad = dilation * (kernel // 2)
        super().__init__(nn.Conv2d(cin, cout, kernel, stride, pad, dilation, bias=False),
                         nn.BatchNorm2d(cout, momentum=_BN_MOMENTUM), nn.ReLU(inplace=True))


class _Residual(nn.Module):
    def __init__(self, channels: int, dilation: int) -> None:
        super().__init__()
        self.body = _ConvBN(channels, channels, dilation=dilation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class SegNet(nn.Module):
    """Per-pixel class logits of normalised RGB.

    ``forward(x)``: x float (B, 3, H, W) normalised by ``config.mean`` / ``std``, H and W
    multiples of 16; returns float (B, num_classes, H, W) (computed at H/2 x W/2 and
    upsampled bilinearly).
    """

    def __init__(self, config: SegNetConfig | None = None) -> None:
        super().__init__()
        self.config = SegNetConfig() if config is None else config
        c0, c1, c2, c3 = self.config.channels
        self.stem = nn.Sequential(_ConvBN(3, c0, stride=2), _ConvBN(c0, c0))  # 1/2
        self.enc1 = nn.Sequential(_ConvBN(c0, c1, stride=2), _Residual(c1, 1))  # 1/4
        self.enc2 = nn.Sequential(_ConvBN(c1, c2, stride=2), _Residual(c2, 1))  # 1/8
        self.enc3 = nn.Sequential(_ConvBN(c2, c3, stride=2),  # 1/16
                                  *(_Residual(c3, d) for d in self.config.dilations))
        self.pool = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Conv2d(c3, c3, 1), nn.ReLU())
        self.dec2 = _ConvBN(c3 + c2, c2, kernel=1)
        self.dec1 = _ConvBN(c2 + c1, c1, kernel=1)
        self.dec0 = _ConvBN(c1 + c0, c0, kernel=1)
        self.head = nn.Conv2d(c0, self.config.num_classes, 1)

    @staticmethod
    def _up(x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
        x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
        return torch.cat([x, skip], dim=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s0 = self.stem(x)
        s1 = self.enc1(s0)
        s2 = self.enc2(s1)
        s3 = self.enc3(s2)
        s3 = s3 + self.pool(s3)
        y = self.dec2(self._up(s3, s2))
        y = self.dec1(self._up(y, s1))
        y = self.dec0(self._up(y, s0))
        return F.interpolate(self.head(y), size=x.shape[-2:], mode="bilinear",
                             align_corners=False)


def fuse_batch_norm(model: SegNet) -> SegNet:
    """Fold every batch norm of an eval-mode ``model`` into its convolution, in place
    (same outputs, fewer passes over memory at inference)."""
    if model.training:
        raise ValueError("fuse_batch_norm needs a model in eval mode")
    for block in model.modules():
        if isinstance(block, _ConvBN) and isinstance(block[1], nn.BatchNorm2d):
            block[0] = torch.nn.utils.fusion.fuse_conv_bn_eval(block[0], block[1])
            block[1] = nn.Identity()
    return model


def normalise(rgb: torch.Tensor, config: SegNetConfig) -> torch.Tensor:
    """uint8 (B, 3, H, W) RGB as the network's float input."""
    mean = torch.tensor(config.mean).view(1, 3, 1, 1)
    std = torch.tensor(config.std).view(1, 3, 1, 1)
    return (rgb.float() / 255.0 - mean) / std


def save_model(model: SegNet, path: str | Path, record: dict | None = None) -> tuple[Path, Path]:
    """Write ``path`` (.pt state_dict) and its .json config (plus ``record``, e.g. the
    training log); returns both paths."""
    pt = Path(path).with_suffix(".pt")
    pt.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().clone().cpu() for k, v in model.state_dict().items()}
    torch.save(state, pt)
    meta = pt.with_suffix(".json")
    meta.write_text(json.dumps({"config": asdict(model.config), "record": record or {}},
                               indent=1) + "\n")
    return pt, meta


def load_model(path: str | Path) -> tuple[SegNet, dict]:
    """The network of ``path`` (.pt beside its .json) in eval mode, and its record.

    Raises ``ValueError`` naming the file when either is missing, unreadable, not the
    expected format, or when the tensors do not fit the config's architecture.
    """
    pt = Path(path).with_suffix(".pt")
    meta = pt.with_suffix(".json")
    for f in (pt, meta):
        if not f.is_file():
            raise ValueError(f"classifier weights file {f} does not exist")
    try:
        info = json.loads(meta.read_text())
        config = SegNetConfig.from_dict(info["config"])
        record = info.get("record", {})
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError,
            ValueError) as exc:
        raise ValueError(f"classifier config {meta} is corrupt: {exc}") from None
    try:
        state = torch.load(pt, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many kinds for a damaged archive
        raise ValueError(f"classifier weights {pt} are corrupt or not a torch state_dict: "
                         f"{type(exc).__name__}: {exc}") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor)
                                              for v in state.values()):
        raise ValueError(f"classifier weights {pt} do not hold a state_dict of tensors")
    model = SegNet(config)
    expected = model.state_dict()
    if set(state) != set(expected):
        diff = sorted(set(state) ^ set(expected))[:4]
        raise ValueError(f"classifier weights {pt} do not match the config's architecture "
                         f"(differing keys such as {diff})")
    bad = [k for k in state if state[k].shape != expected[k].shape]
    if bad:
        raise ValueError(f"classifier weights {pt}: tensor {bad[0]} has shape "
                         f"{tuple(state[bad[0]].shape)}, expected "
                         f"{tuple(expected[bad[0]].shape)}")
    if not all(torch.isfinite(v).all() for v in state.values() if v.is_floating_point()):
        raise ValueError(f"classifier weights {pt} hold non-finite values")
    model.load_state_dict(state)
    model.eval()
    return model, record
