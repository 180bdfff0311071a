"""Figures of thesis §4.6: linear-SVM weights (Fig. 4.13), frame-level PR curves (Fig. 4.11), event F
against m (Fig. 4.10), viewpoint change (Fig. 4.12), and a pitch/yaw plot with detected events."""

from __future__ import annotations

import numpy as np

from nodgaze.geometry import rotation_matrix_to_euler
from nodgaze.nod.features import ANGLE_NAMES

__all__ = ["weights_figure", "pr_figure", "f_vs_m_figure", "viewpoint_figure", "detection_figure"]


def _plt():
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def weights_figure(coefs: np.ndarray, half_window: int = 15, fps: float = 30.0, title: str = ""):
    """Weights of the linear SVM on z-normalised RelRot-AxisDist features (Fig. 4.13).

    ``coefs``: ``(folds, 3 (ΔT+1) + 2)`` weights (mean ± std over folds is drawn)."""
    plt = _plt()
    c = np.atleast_2d(coefs)
    k = half_window + 1
    freqs = np.arange(k) * fps / (2 * half_window + 1)
    mean, std = c.mean(0), c.std(0)
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.2), gridspec_kw={"width_ratios": [3, 3, 3, 1]})
    for i, name in enumerate(ANGLE_NAMES):
        sl = slice(i * k, (i + 1) * k)
        axes[i].bar(freqs, mean[sl], width=0.7 * fps / (2 * half_window + 1), yerr=std[sl], color="C%d" % i)
        axes[i].set_title(f"relative {name}")
        axes[i].set_xlabel("frequency (Hz)")
        axes[i].axhline(0, color="k", lw=0.5)
    axes[0].set_ylabel("SVM weight")
    if c.shape[1] >= 3 * k + 2:
        axes[3].bar([0, 1], mean[3 * k:3 * k + 2], yerr=std[3 * k:3 * k + 2], color="C3")
        axes[3].set_xticks([0, 1], ["axis max", "axis mean"])
        axes[3].axhline(0, color="k", lw=0.5)
    axes[3].set_title("axis distance")
    fig.suptitle(title or "linear SVM weights (Fig. 4.13)")
    fig.tight_layout()
    return fig


def pr_figure(scores: dict, title: str = "frame-level precision-recall (Fig. 4.11)"):
    """``scores``: ``{(features, kernel): (y_true (M,) bool, decision (M,))}`` -> figure, and AP per entry."""
    # in function: scikit-learn adds 0.3-0.6 s to start-up (python -X importtime)
    from sklearn.metrics import average_precision_score, precision_recall_curve

    plt = _plt()
    kernels = sorted({k for _, k in scores})
    fig, axes = plt.subplots(1, len(kernels), figsize=(5 * len(kernels), 4), squeeze=False)
    ap = {}
    for j, kern in enumerate(kernels):
        ax = axes[0, j]
        for (f, k), (y, s) in sorted(scores.items()):
            if k != kern or y.sum() == 0:
                continue
            p, r, _ = precision_recall_curve(y, s)
            ap[(f, k)] = float(average_precision_score(y, s))
            ax.plot(r, p, label=f"{f} (AP {ap[(f, k)]:.2f})")
        ax.set_xlabel("recall")
        ax.set_ylabel("precision")
        ax.set_title(f"{kern} SVM")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig, ap


def f_vs_m_figure(rows: list[dict], metric: str = "event_f1"):
    """Event F against m per feature set and kernel (Fig. 4.10); ``rows``: dicts with ``nod.m`` and the
    metrics ``<features>_<kernel>_<metric>`` (e.g. the per-run rows of an aggregated sweep)."""
    plt = _plt()
    ms = sorted({int(float(r["nod.m"])) for r in rows})
    keys = sorted({k[:-len(metric) - 1] for r in rows for k in r if k.endswith("_" + metric)
                   and not k.startswith(("viewpoint", "online", "shake", "threeclass"))})
    kernels = sorted({k.rsplit("_", 1)[1] for k in keys})
    fig, axes = plt.subplots(1, len(kernels), figsize=(5 * len(kernels), 3.5), squeeze=False)
    for j, kern in enumerate(kernels):
        ax = axes[0, j]
        for key in keys:
            if not key.endswith("_" + kern):
                continue
            ys = [np.mean([float(r[f"{key}_{metric}"]) for r in rows if int(float(r["nod.m"])) == m
                           and r.get(f"{key}_{metric}") not in (None, "")]) for m in ms]
            ax.plot(ms, ys, "o-", label=key[:-len(kern) - 1])
        ax.set_xlabel("m (frames)")
        ax.set_ylabel(metric)
        ax.set_title(f"{kern} SVM")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def viewpoint_figure(metrics: dict, angles, axes_names, feature_sets, kernel: str):
    """Event F against the simulated viewpoint change (Fig. 4.12); angle 0 = the unchanged test set."""
    plt = _plt()
    fig, axs = plt.subplots(1, len(axes_names), figsize=(5 * len(axes_names), 3.5), squeeze=False)
    for j, ax_name in enumerate(axes_names):
        ax = axs[0, j]
        for f in feature_sets:
            xs = [0.0] + [float(a) for a in angles]
            ys = [metrics[f"{f}_{kernel}_event_f1"]] + [metrics[f"viewpoint_{ax_name}{a:g}_{f}_{kernel}_event_f1"]
                                                        for a in angles]
            ax.plot(xs, ys, "o-", label=f)
        ax.set_xlabel(f"viewpoint change in {ax_name} (deg)")
        ax.set_ylabel("event F-score")
        ax.set_title(f"{kernel} SVM")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def detection_figure(seq, detections, truth=None, title: str = ""):
    """Camera-frame pitch and yaw (degrees) over time with detected (and, if given, annotated) events."""
    plt = _plt()
    R = np.where(np.isfinite(seq.R), seq.R, np.nan)
    ypr = np.degrees(rotation_matrix_to_euler(np.nan_to_num(R, nan=0.0)))
    ypr[~np.isfinite(R).all(axis=(1, 2))] = np.nan
    t = seq.time_s
    fig, ax = plt.subplots(2, 1, figsize=(12, 4.5), sharex=True)
    ax[0].plot(t, ypr[:, 1], lw=0.8, color="k")
    ax[0].set_ylabel("pitch (deg)")
    ax[1].plot(t, ypr[:, 0], lw=0.8, color="k")
    ax[1].set_ylabel("yaw (deg)")
    ax[1].set_xlabel("time (s)")
    f0 = int(seq.frame[0])
    colors = {"nod": "C0", "shake": "C1"}

    def span(events, ymin, ymax, alpha):
        for g in events:
            s, e = g.start_frame - f0, min(g.end_frame - f0, len(t) - 1)
            for a in ax:
                a.axvspan(t[s], t[e], ymin=ymin, ymax=ymax, color=colors.get(g.label, "C2"), alpha=alpha, lw=0)

    span(detections, 0.5 if truth is not None else 0.0, 1.0, 0.35)
    if truth is not None:
        span(truth, 0.0, 0.5, 0.2)
    ax[0].set_title(title or ("detected events (top half)" + (", annotated (bottom half)" if truth is not None else ""))
                    + "; blue = nod, orange = shake")
    fig.tight_layout()
    return fig
