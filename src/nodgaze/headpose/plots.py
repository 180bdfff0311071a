"""Figures of HeadFusion runs: error CDF (Fig. 3.10a,e) and error / lost ratio per pose bin (Fig. 3.10b,d).

The numbers come from :mod:`nodgaze.headpose.metrics` (:func:`~nodgaze.headpose.metrics.error_cdf`,
:func:`~nodgaze.headpose.metrics.error_per_pose_bin`); each function returns a matplotlib figure.
"""

from __future__ import annotations

from nodgaze.headpose.metrics import error_cdf

__all__ = ["plot_error_cdf", "plot_error_per_bin"]


def plot_error_cdf(curves: dict, max_deg: float = 30.0):
    """Fig. 3.10a-style CDF of the per-frame mean error; ``curves``: name -> ``(N,)`` errors. Returns a figure."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for name, e in curves.items():
        x, y = error_cdf(e, max_deg=max_deg)
        ax.plot(x, 100 * y, label=name)
    ax.axvline(10, color="0.7", lw=0.8, ls="--")
    ax.set_xlabel("mean angle error (deg)")
    ax.set_ylabel("frames below (%)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def plot_error_per_bin(rows_by_name: dict):
    """Fig. 3.10b,d-style mean error and lost ratio per 10° pose bin; ``rows_by_name``: name -> rows of
    :func:`error_per_pose_bin`. Returns a figure."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.5))
    for name, rows in rows_by_name.items():
        c = [0.5 * (r["lo_deg"] + r["hi_deg"]) for r in rows]
        ax1.plot(c, [r["mean_error_deg"] for r in rows], "o-", label=name)
        ax2.plot(c, [100 * r["lost_ratio"] for r in rows], "o-", label=name)
    ax1.set_xlabel("pose max(|yaw|,|pitch|,|roll|) (deg)")
    ax1.set_ylabel("mean error (deg)")
    ax2.set_xlabel("pose max(|yaw|,|pitch|,|roll|) (deg)")
    ax2.set_ylabel("lost ratio (%)")
    for a in (ax1, ax2):
        a.grid(alpha=0.3)
    ax1.legend()
    return fig
