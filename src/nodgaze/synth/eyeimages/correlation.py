"""Correlation of eye landmarks and gaze on our UnityEyes-style samples (thesis §5.3, Fig. 5.1).

Protocol (thesis §5.3): ``num_samples`` samples (50,000) of random people with a frontal head pose and a
gaze uniform in [-45°, 45°] for pitch and yaw; the 17 landmarks of the CLGM set (16 interior-margin lid
landmarks + the iris centre = mean of the 32 limbus points) in the 640x480 virtual UnityEyes image,
aligned on the global eye centre (``align: eyeball``: the eyeball centre, which the camera puts at the
image centre, so the alignment is a constant shift; ``align: lid_center``: each sample's mean lid
position, reported as a second set of ``*_lidc`` summaries either way). Pearson r between the vertical
landmark position and the gaze pitch, and between the horizontal position and the gaze yaw, per landmark.

Only geometry enters the correlation, so by default no pixels are rendered (``eyes.render_images:
false``); the landmarks are the renderer's own (the same code path as the images). The task is
:func:`nodgaze.synth.eyeimages.tasks.correlate_landmarks_gaze`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["landmark_gaze_correlation", "correlation_summary", "figure_b", "figure_c"]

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


def correlation_summary(r: dict, suffix: str = "") -> dict:
    ry, rx = np.abs(r["r_y_pitch"]), np.abs(r["r_x_yaw"])
    return {f"corr_iris_y_pitch{suffix}": ry[NUM_LID], f"corr_iris_x_yaw{suffix}": rx[NUM_LID],
            f"corr_lid_y_pitch_mean{suffix}": ry[:NUM_LID].mean(), f"corr_lid_x_yaw_mean{suffix}": rx[:NUM_LID].mean()}


def figure_b(r: dict, title: str):
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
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


def figure_c(aligned: np.ndarray, gaze: np.ndarray):
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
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
