"""Each metric against each swept numeric parameter (eta, m, t, ...): mean ± std over the replicates.

One PNG per parameter and page of up to ``per_page`` metrics (``<param>.png``, ``<param>_2.png``, ...):
a panel per metric, x = the parameter's values, y = the group means with std error bars, one line per
combination of the other group keys (e.g. one per ``headpose.variant`` in an eta sweep).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from nodgaze.report.table import SweepTable, sort_key

__all__ = ["numeric_params", "plot_against_params"]


def _is_num(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def numeric_params(t: SweepTable) -> list[str]:
    """Group keys whose values are all numbers and take at least two values."""
    out = []
    for k in t.group_keys:
        vals = {g.get(k) for g in t.groups}
        if len(vals) > 1 and all(_is_num(v) for v in vals):
            out.append(k)
    return out


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "param"


def plot_against_params(t: SweepTable, out_dir: str | Path, per_page: int = 12) -> list[Path]:
    """Write the figures (module docstring) into ``out_dir``; returns their paths (none without a numeric
    swept parameter or without metrics)."""
    params = numeric_params(t)
    if not params or not t.metric_keys:
        return []
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for p in params:
        others = [k for k in t.group_keys if k != p]
        lines: dict[tuple, list[dict]] = {}
        for g in t.groups:
            lines.setdefault(tuple(g.get(k, "") for k in others), []).append(g)
        metrics = [m for m in t.metric_keys if sum(m in g for g in t.groups) > 1]
        for page in range(0, len(metrics), per_page):
            chunk = metrics[page:page + per_page]
            ncol = min(3, len(chunk))
            nrow = math.ceil(len(chunk) / ncol)
            fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
            for ax, m in zip(axes.flat, chunk):
                for key in sorted(lines, key=lambda k: [sort_key(v) for v in k]):
                    gs = sorted((g for g in lines[key] if m in g), key=lambda g: float(g[p]))
                    if not gs:
                        continue
                    label = " ".join(f"{k}={v}" for k, v in zip(others, key)) or None
                    ax.errorbar([float(g[p]) for g in gs], [g[m] for g in gs], yerr=[g[m + "_std"] for g in gs],
                                marker="o", capsize=3, label=label)
                ax.set_xlabel(p)
                ax.set_title(m, fontsize=9)
                ax.grid(alpha=0.3)
                if others and len(lines) > 1:
                    ax.legend(fontsize=7)
            for ax in list(axes.flat)[len(chunk):]:
                ax.axis("off")
            avg = f" (mean ± std over {', '.join(t.averaged_keys)})" if t.averaged_keys else ""
            fig.suptitle(f"metrics against {p}{avg}", fontsize=10)
            fig.tight_layout()
            name = _safe(p) + ("" if page == 0 else f"_{page // per_page + 1}") + ".png"
            fig.savefig(out_dir / name, dpi=100)
            plt.close(fig)
            paths.append(out_dir / name)
    return paths
