"""Sensor effects that make synthetic eyes look like webcam eyes (thesis §5.7.2, docs/eyes.md).

Each effect value is either a number (always that value) or a ``(low, high)`` range sampled uniformly
per image. Order: low resolution (down- then up-sampling by ``downscale``), Gaussian ``blur_sigma``
(output pixels), ``gamma`` (``out = in ** gamma``), additive Gaussian ``noise_std`` (grey levels), JPEG
at ``jpeg_quality``, and last grayscale histogram equalisation ``equalize`` (thesis §5.7.2: the
refinement used for UTMultiview). An effect set to None or 0 is off.
"""

from __future__ import annotations

import cv2
import numpy as np

from nodgaze.core.errors import ConfigError
from nodgaze.core.constraints import Interval

__all__ = ["EFFECT_KEYS", "check_effects", "apply_effects"]

EFFECT_KEYS = ("downscale", "blur_sigma", "gamma", "noise_std", "jpeg_quality", "equalize")


def check_effects(effects: dict) -> dict:
    """Validate effect settings; ConfigError naming the bad key. Returns a JSON-friendly copy."""
    out = {}
    for k, v in effects.items():
        if k not in EFFECT_KEYS:
            raise ConfigError(f"eyes.{k}", f"unknown effect (known: {', '.join(EFFECT_KEYS)})")
        if k == "equalize":
            out[k] = bool(v)
            continue
        if v is None:
            out[k] = None
            continue
        vals = [float(x) for x in (v if isinstance(v, (list, tuple)) else [v])]
        if len(vals) not in (1, 2) or not all(np.isfinite(vals)) or min(vals) < 0:
            raise ConfigError(f"eyes.{k}", f"must be a number >= 0 or a (low, high) range, got {v!r}")
        if k == "jpeg_quality" and max(vals) > 100:
            raise ConfigError(f"eyes.{k}", "JPEG quality must be within 0..100")
        out[k] = vals[0] if len(vals) == 1 else (min(vals), max(vals))
    return out


def _draw(rng: np.random.Generator, v):
    if v is None:
        return None
    if isinstance(v, tuple):
        return float(rng.uniform(v[0], v[1]))
    return float(v)


def apply_effects(image: np.ndarray, effects: dict, rng: np.random.Generator) -> np.ndarray:
    """``image`` float ``(H, W[, 3])`` in [0, 1] -> uint8 with the (checked) ``effects`` applied."""
    img = np.asarray(image, dtype=np.float32)
    h, w = img.shape[:2]
    f = _draw(rng, effects.get("downscale"))
    if f and f > 1.0:
        small = cv2.resize(img, (max(1, round(w / f)), max(1, round(h / f))), interpolation=cv2.INTER_AREA)
        img = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    s = _draw(rng, effects.get("blur_sigma"))
    if s and s > 0:
        img = cv2.GaussianBlur(img, (0, 0), s)
    g = _draw(rng, effects.get("gamma"))
    if g and g > 0 and g != 1.0:
        img = np.clip(img, 0.0, 1.0) ** g
    img = img * 255.0
    n = _draw(rng, effects.get("noise_std"))
    if n and n > 0:
        img = img + rng.normal(0.0, n, img.shape).astype(np.float32)
    out = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    q = _draw(rng, effects.get("jpeg_quality"))
    if q:
        bgr = out if out.ndim == 2 else out[..., ::-1]
        ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(bgr), [cv2.IMWRITE_JPEG_QUALITY, int(round(q))])
        dec = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
        out = dec if out.ndim == 2 else dec[..., ::-1]
    if effects.get("equalize"):
        if out.ndim == 2:
            out = cv2.equalizeHist(out)
        else:
            ycc = cv2.cvtColor(np.ascontiguousarray(out), cv2.COLOR_RGB2YCrCb)
            ycc[..., 0] = cv2.equalizeHist(ycc[..., 0])
            out = cv2.cvtColor(ycc, cv2.COLOR_YCrCb2RGB)
    return np.ascontiguousarray(out)

#: the ranges of the effects' keywords (the functions that hand them on declare them too)
EFFECT_CONSTRAINTS = {"blur_sigma": Interval(0, 100, lo_open=True)}
