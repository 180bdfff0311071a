"""What a dataset holds: the summary and the sample grid of ``task=inspect_data`` (:mod:`nodgaze.data.tasks`; data/README.md).

``python evaluate.py task=inspect_data data=<name> data.root=<path> hydra.run.dir=D`` reads
``cfg.data.source`` (any reader or generator, through the verified cache) and writes ``D/metrics.json``:
``num_samples``, ``num_subjects``, ``image_height``, ``image_width``, the mean gaze and head pitch/yaw in
degrees (docs/conventions.md; over samples with a gaze label, null when there is none), ``num_skipped`` (bad records
skipped with ``data.on_error=skip``), ``num_with_landmarks``, ``cache``; and ``D/samples.png``, a grid of
samples with the gaze drawn as an arrow (also in TensorBoard as ``inspect/samples``).
"""

from __future__ import annotations

import logging

import cv2
import numpy as np
from omegaconf import DictConfig

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.core.training import instantiate
from nodgaze.core.viz import draw_gaze, image_grid

log = logging.getLogger(__name__)


def load_source(cfg: DictConfig, key: str = "source") -> GazeSamples:
    """Instantiate and call ``cfg.data.<key>`` (a ``_partial_`` reader or generator config)."""
    node = cfg.data.get(key) if cfg.get("data") is not None else None
    if node is None:
        raise ConfigError(f"data.{key}", "this data config has no source to inspect")
    src = instantiate(node, f"data.{key}")
    samples = src() if callable(src) else src
    if not isinstance(samples, GazeSamples):
        raise ConfigError(f"data.{key}", f"must produce GazeSamples, got {type(samples).__name__}")
    return samples


def _mean_deg(values: np.ndarray, mask: np.ndarray) -> float:
    v = values[mask]
    v = v[np.isfinite(v)]
    return float(np.degrees(v.mean())) if v.size else float("nan")


def summarize(samples: GazeSamples) -> dict:
    """The numbers ``inspect_data`` reports (module docstring)."""
    s = samples
    g = s.has_gaze & np.isfinite(s.gaze).all(1)
    h = np.isfinite(s.head).all(1)
    out = {
        "num_samples": len(s),
        "num_subjects": int(len({int(i) for i in s.subject.tolist() if i >= 0})),
        "image_height": int(s.images.shape[1]),
        "image_width": int(s.images.shape[2]),
        "image_channels": 1 if s.images.ndim == 3 else int(s.images.shape[3]),
        "num_with_gaze": int(g.sum()),
        "num_with_landmarks": int(s.has_landmarks.sum()),
        "gaze_pitch_mean_deg": _mean_deg(s.gaze[:, 0], g),
        "gaze_yaw_mean_deg": _mean_deg(s.gaze[:, 1], g),
        "gaze_pitch_std_deg": float(np.degrees(s.gaze[g, 0].std())) if g.any() else float("nan"),
        "gaze_yaw_std_deg": float(np.degrees(s.gaze[g, 1].std())) if g.any() else float("nan"),
        "head_pitch_mean_deg": _mean_deg(s.head[:, 0], h),
        "head_yaw_mean_deg": _mean_deg(s.head[:, 1], h),
        "num_skipped": int(s.meta.get("num_skipped", 0)),
    }
    for k in ("dataset", "cache"):
        if k in s.meta:
            out[k] = str(s.meta[k])
    for k in ("num_unlabelled", "eye_reprojection_px_median", "head_x_to_left_eye"):  # dataset-specific checks (Eyediap)
        if k in s.meta:
            out[k] = float(s.meta[k])
    return out


def sample_grid(samples: GazeSamples, num_images: int = 32, seed: int = 0, scale: int = 3) -> np.ndarray:
    """A BGR grid of up to ``num_images`` samples (seeded choice), gaze arrows green, iris centre red."""
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(len(samples), size=min(num_images, len(samples)), replace=False))
    tiles = []
    for i in idx:
        img = samples.images[i]
        big = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
        if np.isfinite(samples.gaze[i]).all():
            big = draw_gaze(big, samples.gaze[i], thickness=2)
        else:
            big = cv2.cvtColor(big, cv2.COLOR_GRAY2BGR) if big.ndim == 2 else big
        iris = samples.landmarks[i, 16]
        if np.isfinite(iris).all():
            cv2.circle(big, (int(iris[0] * scale), int(iris[1] * scale)), 3, (0, 0, 255), -1)
        tiles.append(big)
    return image_grid(tiles, ncols=8)
