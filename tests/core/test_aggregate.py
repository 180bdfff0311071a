"""aggregate_multirun: per-run rows and mean ± std per group from a Hydra multirun folder."""

from __future__ import annotations

import csv
import json

import pytest

from nodgaze.core.aggregate import aggregate_multirun, main


def _job(root, n, overrides, metrics):
    d = root / str(n)
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    (d / "metrics.json").write_text(json.dumps(metrics))


def test_groups_over_seeds(tmp_path):
    vals = {(1, 0): 0.5, (1, 1): 0.7, (3, 0): 0.8, (3, 1): 0.9}
    for i, ((m, s), f) in enumerate(vals.items()):
        _job(tmp_path, i, ["experiment=nod_synthetic", f"nod.m={m}", f"seed={s}"],
             {"f1": f, "name": "x", "n": 10, "bad": None})
    (tmp_path / "10").mkdir()  # a job without metrics is skipped
    t = aggregate_multirun(tmp_path)
    assert t.group_keys == ["nod.m"] and t.metric_keys == ["f1", "n"]
    assert [r["run"] for r in t.runs] == ["0", "1", "2", "3"]
    g1, g3 = t.groups
    assert (g1["nod.m"], g1["n_runs"]) == ("1", 2)
    assert g1["f1"] == pytest.approx(0.6) and g1["f1_std"] == pytest.approx(0.1)
    assert g3["f1"] == pytest.approx(0.85) and g3["f1_std"] == pytest.approx(0.05)
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert [r["kind"] for r in rows] == ["run"] * 4 + ["mean", "mean", "std", "std"]
    assert float(rows[4]["f1"]) == pytest.approx(0.6) and float(rows[6]["f1"]) == pytest.approx(0.1)
    md = (tmp_path / "summary.md").read_text()
    assert "0.600 ± 0.100" in md and "| nod.m | n_runs | f1 | n |" in md


def test_explicit_group_and_metric_filter(tmp_path):
    for i, m in enumerate([1, 1, 5]):
        _job(tmp_path, i, [f"nod.m={m}"], {"a_event_f1": 0.1 * (i + 1), "a_frame_f1": 1.0})
    t = aggregate_multirun(tmp_path, group_by=[], metrics=["*_event_f1"], write=False)
    assert t.metric_keys == ["a_event_f1"] and len(t.groups) == 1 and t.groups[0]["n_runs"] == 3
    assert t.groups[0]["a_event_f1"] == pytest.approx(0.2)


def test_cli(tmp_path, capsys):
    _job(tmp_path, 0, ["nod.m=3"], {"f1": 0.5})
    assert main([str(tmp_path)]) == 0
    assert "summary.md" in capsys.readouterr().out
    assert main([str(tmp_path / "nothing")]) == 2
