"""Small image helpers shared by reports: gaze arrows on eye images, sample grids (OpenCV)."""

from __future__ import annotations

import cv2
import numpy as np


def to_bgr(image: np.ndarray) -> np.ndarray:
    """``(H, W)`` gray or ``(H, W, 3)`` uint8 (or float in [0, 1]) -> ``(H, W, 3)`` uint8 copy."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        img = np.clip(img * 255.0 if img.max() <= 1.0 else img, 0, 255).astype(np.uint8)
    return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR) if img.ndim == 2 else img.copy()


def draw_gaze(image: np.ndarray, pitchyaw, origin=None, length: float | None = None,
              color=(0, 255, 0), thickness: int = 1) -> np.ndarray:
    """Draw the image-plane projection of a gaze (pitch, yaw radians, docs/conventions.md) as an arrow.

    The arrow follows the gaze vector's x (right) and y (down) components, so a gaze up and to the
    camera's left points up-left. ``origin`` defaults to the image centre.
    """
    img = to_bgr(image)
    h, w = img.shape[:2]
    p, y = float(pitchyaw[0]), float(pitchyaw[1])
    length = 0.4 * min(h, w) * 1.6 if length is None else length
    ox, oy = (w / 2.0, h / 2.0) if origin is None else (float(origin[0]), float(origin[1]))
    dx, dy = -np.cos(p) * np.sin(y) * length, -np.sin(p) * length
    cv2.arrowedLine(img, (int(round(ox)), int(round(oy))), (int(round(ox + dx)), int(round(oy + dy))),
                    color, thickness, cv2.LINE_AA, tipLength=0.25)
    return img


def image_grid(images: list[np.ndarray], ncols: int = 8, scale: int = 1, pad: int = 2) -> np.ndarray:
    """Tile equally sized ``(H, W[, 3])`` images into one BGR uint8 grid (``scale`` x nearest upsampling)."""
    if not images:
        raise ValueError("image_grid needs at least one image")
    tiles = [to_bgr(im) for im in images]
    if scale != 1:
        tiles = [cv2.resize(t, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST) for t in tiles]
    h, w = tiles[0].shape[:2]
    nrows = (len(tiles) + ncols - 1) // ncols
    grid = np.full((nrows * (h + pad) + pad, ncols * (w + pad) + pad, 3), 255, np.uint8)
    for i, t in enumerate(tiles):
        r, c = divmod(i, ncols)
        grid[pad + r * (h + pad): pad + r * (h + pad) + h, pad + c * (w + pad): pad + c * (w + pad) + w] = t
    return grid
