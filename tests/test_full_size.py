"""Full-size runs of the documented experiments (docs/RESULTS.md), marked slow: ``make test`` skips them,
``make test-all`` runs them (tens of minutes on a 2-core CPU). Bounds are the documented numbers with
room for the run-to-run spread (the 3DMM fit runs in a background thread)."""

from __future__ import annotations

import json

import pytest

from nodgaze.core.runner import run_task

pytestmark = pytest.mark.slow


def _run(compose_cfg, tmp_path, entry, overrides):
    cfg = compose_cfg(entry, overrides)
    run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    return json.loads((tmp_path / "run" / "metrics.json").read_text())


def test_fig5_1_correlation_full_size(compose_cfg, tmp_path):
    m = _run(compose_cfg, tmp_path, "evaluate", ["experiment=landmark_gaze_correlation",
                                                 f"eyes.cache_dir={tmp_path / 'cache'}"])
    assert m["num_samples"] == 50000
    assert m["corr_iris_x_yaw"] > 0.99 and m["corr_iris_y_pitch"] > 0.99  # RESULTS: 0.994, 0.999
    assert 0.6 < m["corr_lid_y_pitch_mean"] < 0.72 and m["corr_lid_x_yaw_mean"] < 0.2  # 0.660, 0.124


def test_headfusion_synthetic_full_size(compose_cfg, tmp_path):
    m = _run(compose_cfg, tmp_path, "evaluate", ["experiment=headfusion_synthetic",
                                                 f"data.root={tmp_path / 'cache'}", "task.video=false"])
    assert m["frames"] == 600 and m["variant"] == "headfusion" and m["detector"].startswith("dlib(")
    # out-of-model benchmark, dlib: RESULTS chapter 3 measured 4 x 90 frames over 3 seeds (mean about 1.6°,
    # ACC10 ~95%, LR 0); this 4 x 150-frame default run was not measured there, hence the margins
    assert m["mean_error_deg"] < 3.0 and m["acc10"] > 0.85 and m["lost_ratio"] < 0.05


def test_baseline_synthetic_full_size(compose_cfg, tmp_path):
    m = _run(compose_cfg, tmp_path, "train", ["experiment=baseline_synthetic", f"data.root={tmp_path / 'cache'}"])
    assert m["test/angular_error_deg"] < 10.0  # RESULTS: 8.40° on the 4 held-out subjects
