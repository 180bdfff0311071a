"""The back view (issue 22): `profile_back` — both profiles and a turn to ~160° yaw — is tracked through
the back of the head without a loss, with dlib initialisation, as `python evaluate.py
experiment=headfusion_synthetic` runs it (full size: 640x480, 150 frames; a few minutes, hence slow)."""

from __future__ import annotations

import json

import pytest

from nodgaze.core.runner import run_task


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_profile_back_is_not_lost_at_the_back_view(compose_cfg, tmp_path, seed):
    cfg = compose_cfg("evaluate", ["experiment=headfusion_synthetic", f"seed={seed}", "data.sequences=[01_profile_back]",
                                   "task.video=false"])
    run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["01_profile_back/lost_ratio"] <= 0.01, m
    assert m["01_profile_back/acc10_all_frames"] >= 0.95 and m["01_profile_back/mean_error_deg"] < 2.0, m
