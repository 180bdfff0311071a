"""Leave-one-subject-out as a Hydra sweep (``-m data.fold=...``), aggregated per fold and mean ± std."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from writers import write_mpiigaze

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # a LOSO multirun of train.py (~35 s); tests/report/test_sweeps.py's joblib sweep + report stays in the default suite
def test_loso_sweep_then_aggregate(tmp_path):
    write_mpiigaze(tmp_path / "m", people=("p00", "p01", "p02"))
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "train.py", "-m", "data=mpiigaze", f"data.root={tmp_path / 'm'}", "data.fold=0,1,2",
           "debug=fdr", f"hydra.sweep.dir={sweep}", f"data.source.cache_dir={tmp_path / 'cache'}"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    r = subprocess.run([sys.executable, "-m", "nodgaze.core.aggregate", str(sweep)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader((sweep / "summary.csv").open()))
    runs = [row for row in rows if row["kind"] == "run"]
    assert sorted(row["data.fold"] for row in runs) == ["0", "1", "2"]
    assert all(row["num_test_subjects"] in ("1", "1.0") for row in runs)
    mean = next(row for row in rows if row["kind"] == "mean")
    assert mean["n_runs"] in ("3", "3.0") and float(mean["test/angular_error_deg"]) > 0
    assert "±" in (sweep / "summary.md").read_text()
    # rerunning the same sweep skips the finished jobs and runs only the unfinished one
    (sweep / "1" / "metrics.json").write_text('{"complete": false}')
    before = {n: (sweep / n / "metrics.json").read_text() for n in ("0", "2")}
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (r.stdout + r.stderr).count("already finished") == 2
    assert {n: (sweep / n / "metrics.json").read_text() for n in ("0", "2")} == before
    redone = json.loads((sweep / "1" / "metrics.json").read_text())
    assert redone["complete"] is True and redone["test/angular_error_deg"] > 0
