"""The one eye-crop function of the project (thesis §5.6.4, §5.7.4).

The crop is centred on the midpoint of the two eye corners (they do not move with the gaze, so a fixed
crop carries no gaze information by its placement), its width is the corner-to-corner eye width divided by ``eye_width_frac`` (0.5: the
eye spans half the crop, thesis §5.7.4) and its aspect is that of the output (36/60 = 0.6). Training
crops add a random centre shift (in eye widths) and a random size factor (thesis §5.6.4: "random
cropping centers and sizes").

Pixel convention: coordinates have their origin at the top-left *corner* of the top-left pixel (pixel
``i`` spans ``[i, i + 1)``, its centre is ``i + 0.5``), as in UnityEyes and in the renderer, so that a
crop box ``(x0, y0, w, h)`` maps a point ``p`` to ``(p - (x0, y0)) * (out_w / w, out_h / h)`` exactly.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["eye_crop_box", "sample_crop_jitter", "crop_eye"]


def eye_crop_box(landmarks, out_hw=(36, 60), eye_width_frac: float = 0.5, corners=(0, 8),
                 jitter=None) -> np.ndarray:
    """Crop window ``(x0, y0, w, h)`` (image pixels) around the eye of ``landmarks (N, 2)``.

    ``corners``: indices of the two eye corners (UnityEyes interior margin: 0 and 8; dlib's 6 eye points:
    0 and 3). ``jitter``: explicit ``(dx, dy, log_scale)`` (shift in eye widths, log of
    the size factor), e.g. from :func:`sample_crop_jitter`; None = the fixed evaluation crop.
    """
    lm = np.asarray(landmarks, dtype=np.float64)
    if lm.ndim != 2 or lm.shape[1] != 2 or lm.shape[0] <= max(corners):
        raise ValueError(f"landmarks must be (N > {max(corners)}, 2), got {lm.shape}")
    a, b = lm[corners[0]], lm[corners[1]]
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("eye-corner landmarks must be finite")
    eye_w = float(np.hypot(*(b - a)))
    if eye_w <= 0:
        raise ValueError("eye corners coincide")
    cx, cy = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    w = eye_w / float(eye_width_frac)
    if jitter is not None:
        dx, dy, ls = (float(v) for v in jitter)
        cx, cy, w = cx + dx * eye_w, cy + dy * eye_w, w * np.exp(ls)
    h = w * out_hw[0] / out_hw[1]
    return np.array([cx - w / 2, cy - h / 2, w, h])


def sample_crop_jitter(rng: np.random.Generator, center: float = 0.1, scale: float = 0.1, size=None) -> np.ndarray:
    """Random ``(dx, dy, log_scale)``: shifts uniform in ``±center`` eye widths, size factor in ``1 ± scale``."""
    shape = () if size is None else (int(size),)
    dx = rng.uniform(-center, center, shape)
    dy = rng.uniform(-center, center, shape)
    ls = rng.uniform(np.log(1.0 - scale), np.log(1.0 + scale), shape)
    return np.stack([dx, dy, ls], axis=-1)


def crop_eye(image, landmarks, out_hw=(36, 60), jitter=None, rng=None, eye_width_frac: float = 0.5,
             corners=(0, 8)):
    """Crop and resize the eye of ``image (H, W[, C])`` to ``out_hw``; returns ``(crop, landmarks')``.

    ``landmarks (N, 2)`` in image pixels (``corners`` = indices of the eye corners); all N are mapped into the crop. ``jitter``: None for the fixed crop; a number or ``(center, scale)`` for a
    random crop (training, thesis §5.6.4) drawn from ``rng``. The box is snapped to whole pixels (border
    replicated outside the image) and resized with ``cv2.INTER_AREA``; the landmarks go through the same
    snapped box, so they stay exact.
    """
    img = np.asarray(image)
    if img.ndim not in (2, 3) or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"image must be (H, W[, C]), got {img.shape}")
    offsets = None
    if jitter is not None:
        c, s = (float(jitter), float(jitter)) if np.isscalar(jitter) else (float(jitter[0]), float(jitter[1]))
        offsets = sample_crop_jitter(rng if rng is not None else np.random.default_rng(), c, s)
    box = eye_crop_box(landmarks, out_hw, eye_width_frac, corners, offsets)
    x0, y0 = int(np.floor(box[0])), int(np.floor(box[1]))
    x1 = max(int(np.round(box[0] + box[2])), x0 + 1)
    y1 = max(int(np.round(box[1] + box[3])), y0 + 1)
    H, W = img.shape[:2]
    pad = [max(0, -y0), max(0, y1 - H), max(0, -x0), max(0, x1 - W)]
    if any(pad):
        img = cv2.copyMakeBorder(img, pad[0], pad[1], pad[2], pad[3], cv2.BORDER_REPLICATE)
    region = img[y0 + pad[0]:y1 + pad[0], x0 + pad[2]:x1 + pad[2]]
    out_h, out_w = int(out_hw[0]), int(out_hw[1])
    shrink = region.shape[0] >= out_h and region.shape[1] >= out_w
    crop = cv2.resize(region, (out_w, out_h), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    scale = np.array([out_w / (x1 - x0), out_h / (y1 - y0)])
    lm = (np.asarray(landmarks, dtype=np.float64) - np.array([x0, y0])) * scale
    return crop, lm.astype(np.float32)
