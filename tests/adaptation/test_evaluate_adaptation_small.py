"""``evaluate_adaptation`` (task ``adaptation``, thesis ch. 6) run end to end at a small size, with the
trivial baselines of its own metrics: the estimator below the training-mean predictor on the same test
subjects, fine-tuning not diverging from the unadapted estimator (cross-subject), the trained
redirector below the identity (redirecting nothing) on held-out pairs, and the achieved-redirection and selection keys written (docs/adaptation.md); and the component store: a
second job with another t reuses every trained component of the first, another seed or another
redirection learning rate trains what depends on it again (:mod:`nodgaze.core.components`)."""

import json

import numpy as np
import pytest

SMALL = [
    "experiment=redftadap_synthetic", "data.source.num_subjects=8", "data.source.samples_per_subject=80",
    "data.val_subjects=1", "data.test_subjects=2", "data.batch_size=32", "trainer.max_epochs=10",
    "model.net.width=0.0625", "adaptation.rounds=2", "adaptation.ns=[9]",
    "adaptation.methods=[linadap,svradap,ftadap,redftadap,redftadap_noda]", "adaptation.t=4",
    "adaptation.ftadap.lr_select=[0.1,0.03,0.01]", "adaptation.ftadap.select_rounds=1", "adaptation.ftadap.lr_extend=2",
    "adaptation.svradap.C_select=[1.0,100.0]", "adaptation.svradap.gamma_factor_select=[0.1,1.0]",
    "redirection.data.source.num_groups=40", "redirection.data.source.group_size=4", "redirection.data.num_pairs=400",
    "redirection.data.val_pairs=64", "redirection.data.val_groups=8", "redirection.epochs=3",
    "redirection.net.channels=4", "redirection.net.cond_features=8", "redirection.optimizer.lr=3e-3",
    "redirection.domain_adaptation.epochs=4", "redirection.achieved_pairs=60",
    "callbacks=none", "logger=none",
]


def _job(out, store, overrides=()):
    import torch

    from nodgaze.adaptation.tasks import evaluate_adaptation
    from nodgaze.configs import compose
    from nodgaze.core.results import ResultsWriter

    cfg = compose("evaluate", SMALL + [f"hydra.run.dir={out}", f"adaptation.components_dir={store}", *overrides],
                  output_dir=out)
    # one torch thread: the measured numbers below do not depend on the machine's core count (with two
    # threads the float reductions differ and this tiny run's FTAdap gain fell from >0.3 to 0.03 deg)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        torch.manual_seed(0)
        return evaluate_adaptation(cfg, ResultsWriter(out, tensorboard=False))
    finally:
        torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return tmp_path_factory.mktemp("components")


@pytest.fixture(scope="module")
def run(tmp_path_factory, shared_dir, store):
    out = tmp_path_factory.mktemp("adaptation_small")
    return out, _job(out, store)


def test_small_run_beats_its_trivial_baselines(run):
    out, m = run
    saved = json.loads((out / "metrics.json").read_text())
    for key in ("cross_subject_deg", "ftadap_n9_deg", "redftadap_n9_deg", "redftadap_noda_n9_deg", "linadap_n9_deg",
                "svradap_n9_deg", "redirection_achieved_ratio_before_da", "redirection_achieved_ratio_after_da",
                "redirection_achieved_error_deg_before_da", "da_gaze_loss_start", "da_gaze_loss_end",
                "ftadap_lr", "ftadap_lr_grid", "redftadap_lr", "redftadap_lr_grid", "svradap_n9_C",
                "svradap_n9_gamma_factor"):
        assert key in saved and saved[key] is not None, key
    # The estimator far below the training-mean predictor on the same test subjects. Fine-tuning at this
    # size (2 test subjects, 2 rounds, the rate chosen on 1 validation subject) is within the noise of the
    # unadapted estimator, so it is only checked not to diverge: three training seeds measured (cross-subject
    # / FTAdap / RedFTAdap at n = 9) 9.07 / 9.55 / 8.40, 9.26 / - / 9.77, 9.50 / 9.35 / 9.52 degrees. Whether
    # adaptation gains is the ch. 6 tables' finding (docs/RESULTS.md), over 3 seeds and more subjects.
    print("cross-subject", m["cross_subject_deg"], "FTAdap n=9", m["ftadap_n9_deg"], "RedFTAdap n=9",
          m["redftadap_n9_deg"], "mean predictor", m["mean_predictor_deg"])
    assert m["ftadap_n9_deg"] < m["cross_subject_deg"] + 1.0 and m["redftadap_n9_deg"] < m["cross_subject_deg"] + 1.0
    assert m["cross_subject_deg"] < 0.5 * m["mean_predictor_deg"]
    # the trained redirector below the identity (its loss when redirecting nothing) on held-out groups
    # (3 epochs on 400 pairs: 0.0536 against the identity's 0.0550 at one training seed; a few % at others)
    assert m["redirection_val_image_l1"] < 0.98 * m["redirection_val_identity_l1"]
    assert m["redirection_val_seg_l1"] < m["redirection_val_seg_l1_untrained"]
    assert np.isfinite(m["redirection_achieved_ratio_before_da"])
    # domain adaptation lowers the gaze loss (eq. 6.6) on held-out test-subject pairs (the same images and
    # angles before and after, eval mode) against no DA, and both are below the identity field's loss
    print("DA gaze loss", m["da_gaze_loss_start"], "->", m["da_gaze_loss_end"], "identity",
          m["redirection_gaze_loss_identity"], "floor", m["redirection_gaze_loss_estimator_floor"], "epoch",
          m["da_selected_epoch"], "ratio", m["redirection_achieved_ratio_before_da"], "->",
          m["redirection_achieved_ratio_after_da"])
    assert m["da_gaze_loss_end"] < m["da_gaze_loss_start"] < m["redirection_gaze_loss_identity"]
    assert m["redirection_gaze_loss_estimator_floor"] < m["da_gaze_loss_end"]
    assert 1 <= m["da_selected_epoch"] <= 4 and "da_val_gaze_loss_epoch0" in m and "da_val_gaze_loss_epoch4" in m
    assert m["ftadap_lr"] in m["ftadap_lr_grid"] and len(m["ftadap_lr_grid"]) >= 3
    assert (out / "per_subject.csv").is_file()


TRAINED = ("estimator", "redirection", "redirection_da", "ftadap_lr", "svradap_select")


def test_first_job_trains_and_stores_every_component(run, store):
    out, m = run
    saved = json.loads((out / "metrics.json").read_text())
    for c in TRAINED:
        assert saved[f"component_{c}"] == "trained", c
        assert (store / c / saved[f"component_{c}_key"] / "manifest.json").is_file(), c
        assert saved[f"component_{c}_from"] == str(out)


def test_another_t_reuses_every_component(run, store, tmp_path):
    out, m = run
    m2 = _job(tmp_path, store, ["adaptation.t=2", "adaptation.methods=[ftadap,redftadap]"])
    for c in ("estimator", "redirection", "redirection_da", "ftadap_lr"):
        assert m2[f"component_{c}"] == "reused", c
        assert m2[f"component_{c}_key"] == m[f"component_{c}_key"], c
        assert m2[f"component_{c}_from"] == str(out), c
    # reused means the same nets: the same cross-subject error, achieved redirection and FTAdap errors
    for k in ("cross_subject_deg", "redirection_achieved_ratio_before_da", "redirection_achieved_ratio_after_da",
              "da_gaze_loss_end", "ftadap_lr", "ftadap_n9_deg"):
        assert m2[k] == pytest.approx(m[k], rel=1e-6, abs=1e-9), k
    assert m2["redftadap_n9_deg"] != m["redftadap_n9_deg"]  # t itself changed what RedFTAdap trains on
    assert json.loads((tmp_path / "metrics.json").read_text())["component_estimator"] == "reused"


def test_another_redirection_lr_retrains_the_redirection_only(run, store, tmp_path):
    out, m = run
    m3 = _job(tmp_path, store, ["redirection.optimizer.lr=1e-3", "adaptation.methods=[redftadap]",
                                "adaptation.redftadap.lr_select=null"])
    assert m3["component_estimator"] == "reused" and m3["component_ftadap_lr"] == "reused"
    assert m3["component_redirection"] == "trained" and m3["component_redirection_da"] == "trained"
    assert m3["component_redirection_key"] != m["component_redirection_key"]
    assert m3["redirection_val_image_l1"] != m["redirection_val_image_l1"]


def test_another_seed_retrains(run, store, tmp_path):
    out, m = run
    m4 = _job(tmp_path, store, ["seed=7", "adaptation.methods=[ftadap]"])
    assert m4["component_estimator"] == "trained" and m4["component_ftadap_lr"] == "trained"
    assert m4["component_estimator_key"] != m["component_estimator_key"]
    assert m4["cross_subject_deg"] != m["cross_subject_deg"]
