"""nodgaze.report: one table over runs and multiruns (overrides as columns, mean ± std, plots)."""

from __future__ import annotations

import csv
import math
import statistics

import pytest

from nodgaze.core.results import ResultsWriter
from nodgaze.report import main, report


def _job(d, overrides, metrics, complete=True):
    """A run folder as the runner leaves it: .hydra/overrides.yaml + metrics.json (ResultsWriter)."""
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    w = ResultsWriter(d, tensorboard=False)
    w.write_metrics({"provenance/commit": "abc", **metrics, "complete": complete})


def _tree(root):
    """Two multiruns of an eta sweep (seeds 0,1 in one, seed 2 in the other) + a single run + a failed job."""
    errs = {}
    n = 0
    for sweep, seeds in (("a", (0, 1)), ("b", (2,))):
        for eta in (0.5, 1.0, 1.5):
            for seed in seeds:
                e = 1.0 + eta * 0.8 + 0.1 * seed + 0.01 * n
                errs.setdefault(eta, []).append(e)
                _job(root / "headfusion_synthetic" / "multiruns" / sweep / str(n),
                     ["experiment=headfusion_synthetic", f"headpose.eta={eta}", f"seed={seed}",
                      f"hydra.sweep.dir=outputs/x/{sweep}"],
                     {"mean_error_deg": e, "acc10": 1.0 - 0.1 * eta, "variant": "headfusion"})
                n += 1
    _job(root / "headfusion_synthetic" / "multiruns" / "b" / "99", ["experiment=headfusion_synthetic",
         "headpose.eta=0.5", "seed=7"], {"mean_error_deg": 100.0}, complete=False)
    return errs


def test_table_over_runs_and_multiruns(tmp_path):
    errs = _tree(tmp_path)
    t = report(tmp_path)
    assert t.group_keys == ["headpose.eta"] and t.averaged_keys == ["seed"]
    assert t.override_keys == ["experiment", "headpose.eta", "seed"]  # hydra.* overrides are not columns
    assert t.metric_keys == ["acc10", "mean_error_deg"] and len(t.runs) == 9
    assert t.incomplete == ["headfusion_synthetic/multiruns/b/99"]
    for g in t.groups:
        vals = errs[float(g["headpose.eta"])]
        assert g["n_runs"] == 3 and g["averaged"] == "seed=0,1,2"
        assert g["mean_error_deg"] == pytest.approx(statistics.fmean(vals))
        assert g["mean_error_deg_std"] == pytest.approx(statistics.pstdev(vals))
    md = (tmp_path / "report" / "report.md").read_text()
    g0 = t.groups[0]
    assert f"| 0.5 | 3 | {g0['acc10']:.3f} ± {g0['acc10_std']:.3f} | {g0['mean_error_deg']:.3f} ± " in md
    assert "Averaged over: seed" in md and "`experiment=headfusion_synthetic`" in md and "b/99" in md
    rows = list(csv.DictReader((tmp_path / "report" / "report.csv").open()))
    assert [r["kind"] for r in rows] == ["run"] * 9 + ["mean"] * 3 + ["std"] * 3
    assert list(rows[0])[:7] == ["kind", "run", "n_runs", "averaged", "experiment", "headpose.eta", "seed"]
    std15 = next(r for r in rows if r["kind"] == "std" and r["headpose.eta"] == "1.5")
    assert float(std15["mean_error_deg"]) == pytest.approx(statistics.pstdev(errs[1.5]))
    png = tmp_path / "report" / "plots" / "headpose.eta.png"
    assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"


def test_by_metrics_and_out(tmp_path):
    _tree(tmp_path)
    out = tmp_path / "elsewhere"
    t = report(tmp_path, metrics=["mean_*"], by=["seed"], out=out)
    assert t.metric_keys == ["mean_error_deg"] and [g["seed"] for g in t.groups] == ["0", "1", "2"]
    assert t.averaged_keys == ["headpose.eta"] and t.groups[0]["n_runs"] == 3
    assert (out / "report.md").is_file() and (out / "plots" / "seed.png").is_file()
    assert not (tmp_path / "report").exists()
    with pytest.raises(KeyError, match="nod.m"):
        report(tmp_path, by=["nod.m"], write=False)


def test_strings_and_categorical_groups(tmp_path):
    """A categorical sweep (variant) x folds: no plot (no numeric parameter), mean ± std per variant."""
    for i, (v, f) in enumerate([(v, f) for v in ("fhm", "headfusion") for f in (0, 1, 2)]):
        _job(tmp_path / str(i), [f"headpose.variant={v}", f"data.fold={f}"], {"err": float(i), "name": v})
    t = report(tmp_path, plots=True)
    assert t.group_keys == ["headpose.variant"] and t.averaged_keys == ["data.fold"]
    assert [g["err"] for g in t.groups] == [1.0, 4.0]
    assert t.groups[0]["err_std"] == pytest.approx(math.sqrt(2 / 3))
    assert t.paths["plots"] == []


def test_cli(tmp_path, capsys):
    _tree(tmp_path)
    assert main([str(tmp_path), "--metrics", "acc10"]) == 0
    out = capsys.readouterr().out
    assert "9 runs, 3 groups" in out and "report.csv" in out
    assert main([str(tmp_path / "nothing")]) == 2
    (tmp_path / "empty").mkdir()
    assert main([str(tmp_path / "empty")]) == 2
    assert "no run folder" in capsys.readouterr().err


def test_part_commands_share_the_implementation(tmp_path):
    """python -m nodgaze.headpose.report on an eta sweep: its Tab. 3.2-style table plus the shared summary
    table and the plot against eta (the same numbers as nodgaze.report)."""
    from nodgaze.headpose.report import main as headpose_main

    for i, eta in enumerate((0.5, 1.0, 1.5)):
        _job(tmp_path / str(i), ["experiment=headfusion_synthetic", f"headpose.eta={eta}"],
             {"eta": eta, "mean_error_deg": 1.0 + eta, "acc10": 0.9, "variant": "headfusion"})
    assert headpose_main([str(tmp_path), "--by", "eta", "--reference", "1.5"]) == 0
    assert "| eta=1.0 |" in (tmp_path / "headfusion_table.md").read_text()
    md = (tmp_path / "summary.md").read_text()
    assert "| 1.0 | 1 | 0.900 ± 0.000 | 1.000 ± 0.000 | 2.000 ± 0.000 |" in md  # acc10, eta, mean_error_deg
    assert (tmp_path / "plots" / "headpose.eta.png").is_file()
    t = report(tmp_path, write=False)
    assert [g["mean_error_deg"] for g in t.groups] == [1.5, 2.0, 2.5]
