"""Correlation of eye landmarks and gaze on our UnityEyes-style samples (thesis §5.3, Fig. 5.1).

Protocol (thesis §5.3): ``num_samples`` samples (50,000) of random people with a frontal head pose and a
gaze uniform in [-45°, 45°] for pitch and yaw; the 17 landmarks of the CLGM set (16 interior-margin lid
landmarks + the iris centre = mean of the 32 limbus points) in the 640x480 virtual UnityEyes image,
aligned on the global eye centre (``align: eyeball``: the eyeball centre, which the camera puts at the
image centre, so the alignment is a constant shift; ``align: lid_center``: each sample's mean lid
position, reported as a second set of ``*_lidc`` summaries either way). Pearson r between the vertical
landmark position and the gaze pitch, and between the horizontal position and the gaze yaw, per landmark.

Only geometry enters the correlation, so by default no pixels are rendered (``render_images: false``);
the landmarks are the renderer's own (the same code path as the images).
"""

from __future__ import annotations

import time

import numpy as np
from omegaconf import DictConfig

from nodgaze.core.errors import ConfigError
from nodgaze.core.results import ResultsWriter

__all__ = ["landmark_gaze_correlation", "run"]

NUM_LID = 16


def _pearson(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pearson r between the columns of ``a (N, K)`` and ``b (N,)``."""
    a = a - a.mean(axis=0)
    b = b - b.mean()
    den = np.sqrt((a * a).sum(axis=0) * (b * b).sum())
    return (a * b[:, None]).sum(axis=0) / np.where(den > 0, den, np.nan)


def landmark_gaze_correlation(landmarks17: np.ndarray, gaze: np.ndarray, align: str = "eyeball",
                              center=None) -> dict:
    """Per-landmark Pearson r (signed) of y vs pitch and x vs yaw (thesis Fig. 5.1b).

    ``landmarks17 (N, 17, 2)`` image pixels (y down), ``gaze (N, 2)`` pitch/yaw. ``align``: ``eyeball``
    subtracts ``center`` (a fixed point, e.g. the projected eyeball centre), ``lid_center`` each sample's
    mean lid landmark. Returns arrays ``r_y_pitch (17,)``, ``r_x_yaw (17,)`` and the aligned landmarks.
    """
    lm = np.asarray(landmarks17, dtype=np.float64)
    g = np.asarray(gaze, dtype=np.float64)
    if lm.ndim != 3 or lm.shape[1:] != (17, 2) or g.shape != (lm.shape[0], 2) or lm.shape[0] < 3:
        raise ValueError(f"need landmarks (N>=3, 17, 2) and gaze (N, 2), got {lm.shape} and {g.shape}")
    if align == "eyeball":
        c = np.zeros(2) if center is None else np.asarray(center, dtype=np.float64)
        aligned = lm - c
    elif align == "lid_center":
        aligned = lm - lm[:, :NUM_LID].mean(axis=1, keepdims=True)
    else:
        raise ValueError(f"align must be 'eyeball' or 'lid_center', got {align!r}")
    return {"r_y_pitch": _pearson(aligned[:, :, 1], g[:, 0]), "r_x_yaw": _pearson(aligned[:, :, 0], g[:, 1]),
            "aligned": aligned}


def _summary(r: dict, suffix: str = "") -> dict:
    ry, rx = np.abs(r["r_y_pitch"]), np.abs(r["r_x_yaw"])
    return {f"corr_iris_y_pitch{suffix}": ry[NUM_LID], f"corr_iris_x_yaw{suffix}": rx[NUM_LID],
            f"corr_lid_y_pitch_mean{suffix}": ry[:NUM_LID].mean(), f"corr_lid_x_yaw_mean{suffix}": rx[:NUM_LID].mean()}


def _figure_b(r: dict, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = np.arange(1, 18)
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    ax.plot(idx, np.abs(r["r_y_pitch"]), "o-", color="tab:red", label="|r| vertical position vs pitch")
    ax.plot(idx, np.abs(r["r_x_yaw"]), "s-", color="tab:blue", label="|r| horizontal position vs yaw")
    ax.set_xticks(idx)
    ax.set_xlabel("landmark (1-16 interior margin, 17 iris centre)")
    ax.set_ylabel("|Pearson r|")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(title, fontsize=9)
    return fig


def _figure_c(aligned: np.ndarray, gaze: np.ndarray):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.2))
    iris = aligned[:, NUM_LID]
    for ax, x, y, xl, yl in ((axes[0], np.degrees(gaze[:, 1]), iris[:, 0], "gaze yaw (deg)", "iris x (px)"),
                             (axes[1], np.degrees(gaze[:, 0]), iris[:, 1], "gaze pitch (deg)", "iris y (px)")):
        ax.hist2d(x, y, bins=60, cmap="viridis")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    fig.tight_layout()
    return fig


def run(cfg: DictConfig, writer: ResultsWriter) -> dict:
    """Task ``landmark_gaze_correlation``: metrics of Fig. 5.1(b), figures fig5_1b.png / fig5_1c.png (§5.3)."""
    from nodgaze.synth.eyes.dataset import render_samples
    from nodgaze.eyes.eyeball import CAMERA_DISTANCE_MM, FOCAL_PX, FULL_HW

    e = cfg.get("eyes")
    if e is None:
        raise ConfigError("eyes", "the landmark_gaze_correlation task needs an 'eyes:' section")
    n = int(e.get("num_samples", 50000))
    if n < 10:
        raise ConfigError("eyes.num_samples", f"need at least 10 samples, got {n}")
    gaze_range = [float(v) for v in e.get("gaze_range_deg", [45.0, 45.0])]
    align = str(e.get("align", "eyeball"))
    if align not in ("eyeball", "lid_center"):
        raise ConfigError("eyes.align", f"must be 'eyeball' or 'lid_center', got {align!r}")
    paths = cfg.get("paths", {})
    shared = paths.get("shared_dir") if paths else None
    cache_dir = e.get("cache_dir") or ((paths.get("cache_dir") + "/synth_eyes") if paths and paths.get("cache_dir")
                                       else None)
    t0 = time.perf_counter()
    s = render_samples(num_samples=n, domain="synthetic", gaze_range_deg=gaze_range, head_range_deg=(0.0, 0.0),
                       seed=int(e.get("seed", 0)), num_workers=e.get("num_workers"), cache_dir=cache_dir,
                       cache=bool(e.get("cache", True)), images=bool(e.get("render_images", False)),
                       shared_dir=shared)
    gen_s = time.perf_counter() - t0
    full = s.arrays["full_landmarks55"]
    lm17 = np.concatenate([full[:, :NUM_LID], full[:, 23:].mean(axis=1, keepdims=True)], axis=1)
    gaze = s.samples.gaze.astype(np.float64)
    center = (FULL_HW[1] / 2.0, FULL_HW[0] / 2.0)  # the eyeball centre, at distance CAMERA_DISTANCE_MM
    main = landmark_gaze_correlation(lm17, gaze, align, center)
    other = landmark_gaze_correlation(lm17, gaze, "lid_center" if align == "eyeball" else "eyeball", center)
    metrics = {"num_samples": n, "align": align, "gaze_range_pitch_deg": gaze_range[0],
               "gaze_range_yaw_deg": gaze_range[1], "generation_s": gen_s,
               "camera_distance_mm": CAMERA_DISTANCE_MM, "focal_px": FOCAL_PX}
    metrics.update(_summary(main))
    metrics.update(_summary(other, "_lidc" if align == "eyeball" else "_eyeball"))
    for i in range(17):
        metrics[f"corr_y_pitch_l{i + 1:02d}"] = float(abs(main["r_y_pitch"][i]))
        metrics[f"corr_x_yaw_l{i + 1:02d}"] = float(abs(main["r_x_yaw"][i]))
        metrics[f"signed_r_y_pitch_l{i + 1:02d}"] = float(main["r_y_pitch"][i])
        metrics[f"signed_r_x_yaw_l{i + 1:02d}"] = float(main["r_x_yaw"][i])
    writer.write_metrics(metrics)
    title = (f"Fig. 5.1(b) on nodgaze.synth.eyes: {n} frontal samples, gaze U(±{gaze_range[0]:g}°, "
             f"±{gaze_range[1]:g}°), align={align}")
    writer.save_figure(_figure_b(main, title), "fig5_1b.png", tag="landmark_gaze_correlation/fig5_1b")
    writer.save_figure(_figure_c(main["aligned"], gaze), "fig5_1c.png", tag="landmark_gaze_correlation/fig5_1c")
    return metrics
