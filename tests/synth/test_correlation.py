"""Landmark/gaze correlation experiment of thesis §5.3, Fig. 5.1 (task landmark_gaze_correlation)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.core.runner import run_task
from nodgaze.synth.eyeimages.correlation import landmark_gaze_correlation


def test_pearson_on_known_linear_data():
    rng = np.random.default_rng(0)
    g = rng.uniform(-0.7, 0.7, (500, 2))
    lm = rng.normal(0, 1, (500, 17, 2))
    lm[:, 16, 0] = -30 * g[:, 1]          # iris x falls with yaw (exactly linear)
    lm[:, 16, 1] = -25 * g[:, 0] + 0.01 * rng.normal(size=500)
    r = landmark_gaze_correlation(lm, g)
    assert r["r_x_yaw"][16] == pytest.approx(-1.0, abs=1e-12)
    assert r["r_y_pitch"][16] == pytest.approx(-1.0, abs=1e-4)
    assert np.all(np.abs(r["r_y_pitch"][:16]) < 0.2)
    with pytest.raises(ValueError):
        landmark_gaze_correlation(lm[:, :16], g)


def test_task_on_the_renderer(compose_cfg, tmp_path):
    cfg = compose_cfg("evaluate", ["experiment=landmark_gaze_correlation", "eyes.num_samples=600",
                                   "eyes.cache=false", "eyes.num_workers=1"])
    assert cfg.task.name == "landmark_gaze_correlation" and cfg.task_name == "landmark_gaze_correlation"
    out = run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["num_samples"] == 600 and out["corr_iris_x_yaw"] == m["corr_iris_x_yaw"]
    # thesis §5.3: iris r close to 1, lids strongly tied to pitch, weakly to yaw
    assert m["corr_iris_x_yaw"] > 0.95 and m["corr_iris_y_pitch"] > 0.95
    assert m["corr_lid_y_pitch_mean"] > 0.45
    assert m["corr_lid_x_yaw_mean"] < 0.3
    assert m["corr_lid_y_pitch_mean"] > 2 * m["corr_lid_x_yaw_mean"]
    assert 0 <= m["corr_y_pitch_l04"] <= 1 and "signed_r_x_yaw_l17" in m
    assert m["signed_r_x_yaw_l17"] < 0  # positive yaw = towards image left (docs/conventions.md)
    assert (tmp_path / "run" / "fig5_1b.png").stat().st_size > 5000


def test_task_rejects_bad_config(compose_cfg, tmp_path):
    cfg = compose_cfg("evaluate", ["experiment=landmark_gaze_correlation", "task.align=nose"])
    from nodgaze.synth.eyeimages.tasks import correlate_landmarks_gaze as run
    from nodgaze.core.results import ResultsWriter

    with pytest.raises(ConfigError, match="task.align"):
        run(cfg, ResultsWriter(tmp_path, tensorboard=False))
