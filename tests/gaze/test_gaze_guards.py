"""Guards: each gaze model of chapter 5, trained end to end on the embedded real-like subjects at a small
size, errs at most half as much as the trivial baseline computed here on the same split — the
training-mean predictor (the mean training gaze for every test eye). The old end-to-end bound
``0 < error < 90`` passed a model that learnt nothing (the mean predictor gives ~32° there; issue 19).
``NODGAZE_GUARD_SWAP=1`` scores the mean predictor in the model's place (the check that the guard fails).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from nodgaze.configs import compose
from nodgaze.core.runner import run_task
from nodgaze.core.training import instantiate
from nodgaze.geometry import angular_error_deg, pitchyaw_to_vector

SWAP = bool(os.environ.get("NODGAZE_GUARD_SWAP"))
SMALL = ["data.source.samples_per_subject=80", "data.synthetic.samples_per_subject=400", "clgm.num_samples=400",
         "trainer.max_epochs=4", "pretrain.epochs=1", "callbacks.rich_progress_bar=null", "logger=csv",
         "seed=0"]


def _mean_predictor_error(cfg) -> float:
    dm = instantiate(cfg.data, "data")
    dm.setup("fit")
    train, test = dm.splits["train"], dm.splits["test"]
    pred = np.repeat(np.asarray(train.gaze, np.float64).mean(0, keepdims=True), len(test), axis=0)
    return float(np.mean(angular_error_deg(pitchyaw_to_vector(pred), pitchyaw_to_vector(np.asarray(test.gaze)))))


# clgm_synthetic (the thesis's model) in the default suite; the other three (~35 s each on an idle machine) in
# the slow one
@pytest.mark.parametrize("experiment", ["clgm_synthetic", *(pytest.param(e, marks=pytest.mark.slow)
                                                          for e in ("crtclgm_synthetic", "mtl_synthetic",
                                                                    "baseline_synthetic"))])
def test_gaze_model_beats_the_training_mean_predictor(experiment, tmp_path):
    cfg = compose("train", [f"experiment={experiment}", *SMALL], output_dir=tmp_path)
    m = run_task(cfg, cfg.task.fn, run_dir=tmp_path)
    mean_err = _mean_predictor_error(cfg)
    err = mean_err if SWAP else m["test/angular_error_deg"]
    print(f"{experiment}: test error {m['test/angular_error_deg']:.2f}°, training-mean predictor {mean_err:.2f}°")
    assert mean_err > 10.0, mean_err  # the test gaze spreads (±30° pitch, ±40° yaw): the baseline is no straw man
    assert err <= 0.5 * mean_err, (experiment, err, mean_err)
