"""Tab. 3.2/3.3-style comparison tables and Fig. 3.10 comparison plots from a HeadFusion sweep.

``python -m nodgaze.headpose.report <sweep_dir> [--by variant|eta] [--reference headfusion]`` after e.g.
``python evaluate.py -m experiment=headfusion_synthetic headpose.variant=mean_shape,3dmm,fhm,headfusion``:
writes ``headfusion_table.md`` (one row per run: yaw/pitch/roll, mean (std), S-mean, ACC10, LR, O-LR,
landmark error, paired z-test of the per-frame errors against the reference run, §3.6.3) and
``compare_error_cdf.png`` / ``compare_error_per_pose_bin.png`` into the sweep folder, after the generic
tables and plots of every metric against the swept parameters (``summary.md`` / ``summary.csv`` /
``plots/``, mean ± std over seeds or sequences) of :mod:`nodgaze.report`, the one implementation.
With ``--seeds`` (a sweep over ``seed=0,1,2``): mean ± std over seeds per configuration and a block
bootstrap over sequences (:mod:`nodgaze.headpose.significance`), written to ``headfusion_seed_table.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from nodgaze.core.aggregate import aggregate_multirun
from nodgaze.core.errors import DataError
from nodgaze.headpose import metrics as M
from nodgaze.headpose.outputs import read_errors_csv
from nodgaze.headpose.plots import plot_error_cdf, plot_error_per_bin
from nodgaze.headpose.significance import seed_table

__all__ = ["compare_runs", "compare_plots", "headfusion_table", "main"]


def compare_plots(run_dirs: list[Path], out_dir: Path, label_key: str = "variant") -> list[Path]:
    """Fig. 3.10a,b,d across runs: error CDF and mean error / lost ratio per 10° pose bin, one curve per
    run, written as ``out_dir/compare_error_cdf.png`` and ``compare_error_per_pose_bin.png``."""
    curves, bins = {}, {}
    for d in run_dirs:
        mp = Path(d) / "metrics.json"
        if not mp.is_file():
            continue
        m = json.loads(mp.read_text())
        label = f"eta={m.get('eta')}" if label_key == "eta" else str(m.get(label_key, Path(d).name))
        err, pose, tr = read_errors_csv(Path(d)), read_errors_csv(Path(d), "pose_deg"), read_errors_csv(Path(d), "tracked")
        if not err:
            continue
        keys = sorted(err)
        e = np.array([err[k] for k in keys])
        curves[label] = e
        if pose:
            bins[label] = M.error_per_pose_bin(e, np.array([pose.get(k, np.nan) for k in keys]),
                                               np.array([tr.get(k, 0.0) > 0 for k in keys]))
    out = []
    if curves:
        for name, fig in (("compare_error_cdf.png", plot_error_cdf(curves)),
                          ("compare_error_per_pose_bin.png", plot_error_per_bin(bins) if bins else None)):
            if fig is None:
                continue
            fig.savefig(out_dir / name, dpi=120, bbox_inches="tight")
            plt.close(fig)
            out.append(out_dir / name)
    return out


def compare_runs(run_dirs: list[Path], reference: str = "headfusion", label_key: str = "variant") -> str:
    """A Tab. 3.2/3.3-style markdown table of HeadFusion runs (one per variant or eta) with the paired
    z-test (§3.6.3) of each run's per-frame mean errors against the ``reference`` run on the frames both
    track: † = significantly different from the reference with p < 0.01."""
    rows = []
    for d in run_dirs:
        mp = Path(d) / "metrics.json"
        if not mp.is_file():
            continue
        m = json.loads(mp.read_text())
        if "mean_error_deg" not in m:
            continue
        label = m.get(label_key, Path(d).name)
        if label_key == "eta":
            label = f"eta={label}"
        rows.append((str(label), m, read_errors_csv(Path(d))))
    if not rows:
        raise DataError(str(run_dirs[0]) if run_dirs else ".", "no HeadFusion run with metrics.json found")
    ref = next((r for r in rows if r[0] == reference or r[0] == f"eta={reference}"), rows[-1])
    lines = ["| approach | yaw | pitch | roll | mean (std) | S-mean | ACC10 | LR | O-LR | landmarks px (6) | z vs "
             + ref[0] + " | fps |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def f(x, fmt="{:.2f}"):
        return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else fmt.format(x)

    for label, m, errs in rows:
        mark, zs = "", "—"
        if label != ref[0]:
            keys = sorted(set(errs) & set(ref[2]))
            zt = M.paired_z_test([errs[k] for k in keys], [ref[2][k] for k in keys])
            if np.isfinite(zt.p_value):
                mark = "†" if zt.p_value < 0.01 else ""
                zs = f"{zt.z:+.1f} (p={zt.p_value:.2g}, n={zt.n})"
        lines.append(f"| {label} | {f(m.get('yaw_error_deg'))} | {f(m.get('pitch_error_deg'))} | "
                     f"{f(m.get('roll_error_deg'))} | {f(m.get('mean_error_deg'))} ({f(m.get('std_error_deg'), '{:.1f}')}){mark} | "
                     f"{f(m.get('speaking_mean_error_deg'))} | {f(m.get('acc10'), '{:.1%}')} | "
                     f"{f(m.get('lost_ratio'), '{:.1%}')} | {f(m.get('occlusion_lost_ratio'), '{:.1%}')} | "
                     f"{f(m.get('landmark6_error_px'))} | {zs} | "
                     f"{f(m.get('fps'), '{:.1f}')} |")
    return "\n".join(lines)


def headfusion_table(sweep_dir: str | Path, reference: str = "headfusion", by: str = "variant") -> str:
    """The table of the runs of ``sweep_dir`` (also written to ``headfusion_table.md``) and the comparison
    figures."""
    sweep = Path(sweep_dir)
    if not sweep.is_dir():
        raise FileNotFoundError(f"{sweep}: not a folder")
    dirs = sorted((p for p in sweep.iterdir() if p.is_dir() and (p / "metrics.json").is_file()),
                  key=lambda p: (len(p.name), p.name))
    table = compare_runs(dirs, reference, by)
    (sweep / "headfusion_table.md").write_text(table + "\n")

    aggregate_multirun(sweep)
    for p in compare_plots(dirs, sweep, by):
        print(f"wrote {p}", file=sys.stderr)
    return table


def main(argv: list[str] | None = None) -> int:
    """``python -m nodgaze.headpose.report <sweep_dir> [--reference headfusion] [--by variant|eta]``."""
    ap = argparse.ArgumentParser(prog="python -m nodgaze.headpose.report",
                                 description="Tab. 3.2/3.5-style table with paired z-tests of a multirun folder")
    ap.add_argument("sweep_dir")
    ap.add_argument("--reference", default="headfusion")
    ap.add_argument("--by", default="variant", choices=["variant", "eta"])
    ap.add_argument("--seeds", action="store_true",
                    help="group runs by their overrides without seed=: mean ± std over seeds and a block bootstrap "
                         "over sequences against --reference (nodgaze.headpose.significance; e.g. "
                         "--reference variant=headfusion); writes headfusion_seed_table.md")
    ap.add_argument("--with", dest="extra", action="append", default=[],
                    help="(--seeds) another sweep folder whose runs join the table (e.g. the reference runs)")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if a.seeds:
            dirs = [p for d in [a.sweep_dir, *a.extra] if Path(d).is_dir() for p in sorted(Path(d).iterdir())
                    if p.is_dir()]
            table = seed_table(dirs, a.reference)
            (Path(a.sweep_dir) / "headfusion_seed_table.md").write_text(table + "\n")
            print(table)
            return 0
        table = headfusion_table(a.sweep_dir, a.reference, a.by)
    except (FileNotFoundError, DataError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
