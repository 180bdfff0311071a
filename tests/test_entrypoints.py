"""The root Hydra shims as a user runs them: one real (tiny) training run, and clear config errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TINY = ["data.source.num_subjects=5", "data.source.samples_per_subject=24", "data.val_subjects=1",
        "data.test_subjects=1", "data.batch_size=16", "data.synthetic.samples_per_subject=64"]


def _run(script: str, args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / script), *args], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)


def test_train_writes_metrics_and_tensorboard(tmp_path):
    run_dir = tmp_path / "run"
    r = _run("train.py", [f"hydra.run.dir={run_dir}", "trainer.max_epochs=2", "callbacks.rich_progress_bar=null",
                          *TINY], tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((run_dir / "metrics.json").read_text())
    # a real error on held-out subjects: finite, positive, far below chance for +-30/40 deg labels
    assert 0.0 < m["test/angular_error_deg"] < 60.0
    assert m["num_test_subjects"] == 1 and m["num_train_subjects"] == 3 and m["num_skipped"] == 0
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir / "tensorboard"))
    acc.Reload()
    tags = acc.Tags()
    assert "val/angular_error_deg" in tags["scalars"] and "test/angular_error_deg" in tags["scalars"]
    assert "val/gaze_samples" in tags["images"]
    assert (run_dir / "checkpoints" / "best.ckpt").is_file()


def test_bad_config_value_is_one_clear_line(tmp_path):
    r = _run("train.py", [f"hydra.run.dir={tmp_path / 'bad'}", "data.batch_size=-4", *TINY[:2]], tmp_path)
    assert r.returncode == 2
    # the start-of-run check (nodgaze.core.config) names the key and the range allowed
    assert "config value 'data.batch_size': must be a number in [1, 1e+06], got -4" in r.stderr
    assert "Traceback" not in r.stderr


def test_evaluate_without_checkpoint_says_what_to_give(tmp_path):
    r = _run("evaluate.py", [f"hydra.run.dir={tmp_path / 'ev'}"], tmp_path)
    assert r.returncode == 2 and "ckpt_path" in r.stderr


def test_debug_fdr_runs_one_batch_of_each_stage(tmp_path):
    run_dir = tmp_path / "fdr"
    r = _run("train.py", ["debug=fdr", f"hydra.run.dir={run_dir}", "callbacks.rich_progress_bar=null", *TINY], tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["test/angular_error_deg"] > 0 and "best_ckpt" not in m  # fast_dev_run saves no checkpoint


def test_a_typed_field_of_the_wrong_type_is_one_line_too(tmp_path):
    # Hydra refuses it while composing (before the config check): cli() gives it the check's one line, exit 2
    r = _run("evaluate.py", ["experiment=redftadap_synthetic", "adaptation.ftadap.lr=abc"], tmp_path)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.strip() == "error: config value 'adaptation.ftadap.lr': expected a number, got 'abc'"
