"""Hydra tasks on synthetic eye sets, and the ``eyes`` config group's schema (eye-set generation).

``python evaluate.py experiment=landmark_gaze_correlation`` runs :func:`correlate_landmarks_gaze`
(thesis §5.3, Fig. 5.1) on the set of ``cfg.eyes`` (``conf/eyes/*.yaml`` extend :class:`EyeSetConfig`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import ClassVar, List, Optional

import numpy as np
from omegaconf import DictConfig

from nodgaze.core.config import structured_config
from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter
from nodgaze.core.constraints import Options
from nodgaze.core.schemas import TaskConfig
from nodgaze.eyes.eyeball import CAMERA_DISTANCE_MM, FOCAL_PX, FULL_HW
from nodgaze.synth.eyeimages.correlation import correlation_summary, figure_b, figure_c, landmark_gaze_correlation
from nodgaze.synth.eyeimages.dataset import render_samples
from nodgaze.synth.eyeimages.sampling import DOMAINS

__all__ = ["EyeSetConfig", "LandmarkGazeTaskConfig", "correlate_landmarks_gaze"]

ALIGN = ("eyeball", "lid_center")


@dataclass
class EyeSetConfig:
    """A rendered eye set (:func:`nodgaze.synth.eyeimages.render_samples`): the ``eyes`` config group."""

    domain: str = "synthetic"  # synthetic (a new person per sample) | real_like (subjects with kappa and bias)
    num_samples: int = 50000  # thesis §5.3: 50,000 UnityEyes samples
    gaze_range_deg: List[float] = (45.0, 45.0)  # (max |pitch|, max |yaw|), uniform (thesis: [-45°, 45°] both)
    head_range_deg: List[float] = (0.0, 0.0)  # (max |pitch|, max |yaw|) of the head; (0, 0) = frontal
    seed: int = 0
    num_workers: Optional[int] = None  # null = all cores
    render_images: bool = False  # false: landmarks and labels only (what the correlation uses)
    cache: bool = True  # data/cache/synth_eyes, keyed by every generation parameter
    cache_dir: Optional[str] = None  # null = <paths.cache_dir>/synth_eyes

    def __post_init__(self):
        if self.domain not in DOMAINS:
            raise ConfigError("eyes.domain", f"must be one of {', '.join(DOMAINS)}, got {self.domain!r}")
        if int(self.num_samples) < 10:
            raise ConfigError("eyes.num_samples", f"need at least 10 samples, got {self.num_samples}")
        self.gaze_range_deg = [float(v) for v in self.gaze_range_deg]
        self.head_range_deg = [float(v) for v in self.head_range_deg]

    def render(self, shared_dir=None, default_cache_dir=None):
        return render_samples(num_samples=int(self.num_samples), domain=self.domain,
                              gaze_range_deg=self.gaze_range_deg, head_range_deg=self.head_range_deg,
                              seed=int(self.seed), num_workers=self.num_workers,
                              cache_dir=self.cache_dir or default_cache_dir, cache=bool(self.cache),
                              images=bool(self.render_images), shared_dir=shared_dir)


@dataclass
class LandmarkGazeTaskConfig(TaskConfig):
    """``task=landmark_gaze_correlation`` (:func:`correlate_landmarks_gaze`)."""

    align: str = "eyeball"  # global eye centre: eyeball (fixed image point) | lid_center (per-sample lid mean)

    _parameter_constraints: ClassVar[dict] = {"align": Options(ALIGN)}


def correlate_landmarks_gaze(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Task ``landmark_gaze_correlation``: metrics of Fig. 5.1(b), figures fig5_1b.png / fig5_1c.png (§5.3);
    the protocol is in :mod:`nodgaze.synth.eyeimages.correlation`."""
    if cfg.get("eyes") is None:
        raise ConfigError("eyes", "the landmark_gaze_correlation task needs an eye set (- /eyes: frontal)")
    e = structured_config(EyeSetConfig, cfg.eyes, "eyes")
    align = structured_config(LandmarkGazeTaskConfig, cfg.task, "task").align
    t0 = time.perf_counter()
    s = e.render(cfg.paths.shared_dir, f"{cfg.paths.cache_dir}/synth_eyes")
    gen_s = time.perf_counter() - t0
    n = int(e.num_samples)
    gaze_range = e.gaze_range_deg
    full = s.arrays["full_landmarks55"]
    lm17 = np.concatenate([full[:, :16], full[:, 23:].mean(axis=1, keepdims=True)], axis=1)
    gaze = s.samples.gaze.astype(np.float64)
    center = (FULL_HW[1] / 2.0, FULL_HW[0] / 2.0)  # the eyeball centre, at distance CAMERA_DISTANCE_MM
    main = landmark_gaze_correlation(lm17, gaze, align, center)
    other = landmark_gaze_correlation(lm17, gaze, "lid_center" if align == "eyeball" else "eyeball", center)
    metrics = {"num_samples": n, "align": align, "gaze_range_pitch_deg": gaze_range[0],
               "gaze_range_yaw_deg": gaze_range[1], "generation_s": gen_s,
               "camera_distance_mm": CAMERA_DISTANCE_MM, "focal_px": FOCAL_PX}
    metrics.update(correlation_summary(main))
    metrics.update(correlation_summary(other, "_lidc" if align == "eyeball" else "_eyeball"))
    for i in range(17):
        metrics[f"corr_y_pitch_l{i + 1:02d}"] = float(abs(main["r_y_pitch"][i]))
        metrics[f"corr_x_yaw_l{i + 1:02d}"] = float(abs(main["r_x_yaw"][i]))
        metrics[f"signed_r_y_pitch_l{i + 1:02d}"] = float(main["r_y_pitch"][i])
        metrics[f"signed_r_x_yaw_l{i + 1:02d}"] = float(main["r_x_yaw"][i])
    writer.write_metrics(metrics)
    title = (f"Fig. 5.1(b) on nodgaze.synth.eyeimages: {n} frontal samples, gaze U(±{gaze_range[0]:g}°, "
             f"±{gaze_range[1]:g}°), align={align}")
    writer.save_figure(figure_b(main, title), "fig5_1b.png", tag="landmark_gaze_correlation/fig5_1b")
    writer.save_figure(figure_c(main["aligned"], gaze), "fig5_1c.png", tag="landmark_gaze_correlation/fig5_1c")
    return metrics
