"""Videos of episodes: frame writing (mp4 or gif) and a map inset for the chase view."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .costmaps import cost_colormap


def write_video(frames: list[np.ndarray], path: Path, fps: int) -> Path:
    """Write uint8 (H, W, 3) frames as .gif (Pillow) or .mp4 (OpenCV); returns ``path``."""
    path = Path(path)
    if not frames:
        raise ValueError("no frames to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)
    elif path.suffix == ".mp4":
        import cv2

        h, w = frames[0].shape[:2]
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
        if not out.isOpened():
            raise RuntimeError("OpenCV cannot write mp4 here; write a .gif instead")
        for f in frames:
            out.write(np.ascontiguousarray(f[..., ::-1]))
        out.release()
    else:
        raise ValueError(f"output must end in .gif or .mp4, got {path.name!r}")
    return path


def cost_image(cost: np.ndarray, known: np.ndarray | None = None) -> np.ndarray:
    """uint8 (rows, cols, 3) picture of a [0, 1] cost map (red = impassable, grey = unknown),
    row 0 at the top (image order), from a map whose row 0 is the lowest y."""

    below_one = float(np.nextafter(np.float32(1), np.float32(0)))
    rgb = (cost_colormap()(np.clip(cost, 0.0, below_one) / below_one)[..., :3] * 255)
    rgb = rgb.astype(np.uint8)
    rgb[cost >= 1.0] = (215, 25, 28)
    if known is not None:
        rgb[~known] = (128, 128, 128)
    return np.ascontiguousarray(rgb[::-1])


def add_inset(frame: np.ndarray, inset: np.ndarray, side: int, margin: int = 8) -> np.ndarray:
    """``frame`` with ``inset`` scaled to ``side`` pixels (longest side) at its top right."""
    import cv2

    h, w = inset.shape[:2]
    scale = side / max(h, w)
    small = cv2.resize(inset, (max(1, round(w * scale)), max(1, round(h * scale))),
                       interpolation=cv2.INTER_AREA)
    out = frame.copy()
    sh, sw = small.shape[:2]
    y0, x0 = margin, frame.shape[1] - sw - margin
    out[y0 - 2:y0 + sh + 2, x0 - 2:x0 + sw + 2] = 255  # white frame
    out[y0:y0 + sh, x0:x0 + sw] = small
    return out


def draw_track(image: np.ndarray, xy: np.ndarray, origin: tuple[float, float],
               resolution: float, colour: tuple[int, int, int], thickness: int = 2) -> None:
    """Draw world points ``xy`` (N, 2) as a polyline on a map ``image`` (row 0 at the top)."""
    import cv2

    if len(xy) < 2:
        return
    rows = image.shape[0]
    px = (np.asarray(xy)[:, 0] - origin[0]) / resolution
    py = rows - 1 - (np.asarray(xy)[:, 1] - origin[1]) / resolution
    pts = np.round(np.stack([px, py], axis=1)).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(image, [pts], False, colour, thickness, lineType=cv2.LINE_AA)
