"""Hydra targets nod_loso / nod_cross / nod_apply / nod_test / nod_crossgen end to end on tiny data (keys of the issue)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nodgaze.core.runner import run_task
from nodgaze.nod.features import FEATURE_SETS
from nodgaze.synth.motion import MotionConfig, generate_dataset, write_dataset

TINY = ["nod.generator.n_persons=3", "nod.generator.duration_s=40", "nod.viewpoint_angles=[20.0]",
        "nod.viewpoint_axes=[pitch]", "nod.grid.linear.C=[0.1]", "nod.grid.rbf.C=[1.0]",
        "nod.grid.rbf.gamma=[0.01]", "nod.max_pos=300", "nod.cv=3"]


def _run(compose_cfg, tmp_path, overrides, name="run"):
    cfg = compose_cfg("evaluate", overrides + [f"paths.cache_dir={tmp_path / 'cache'}"])
    run_dir = tmp_path / name
    run_task(cfg, cfg.task.fn, run_dir=run_dir)
    return json.loads((run_dir / "metrics.json").read_text()), run_dir


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("pairs")
    ds = generate_dataset(4, MotionConfig(duration_s=45.0, shake_rate=(3.0, 3.0)), seed=11)
    write_dataset(root, ds)
    # two files per person: the manifest groups them for leave-one-person-out
    (root / "manifest.csv").write_text("file,person\np00,A\np01.pose.csv,A\np02,B\np03,B\n")
    return root


def test_nod_synthetic_keys(compose_cfg, tmp_path):
    m, run_dir = _run(compose_cfg, tmp_path, ["experiment=nod_synthetic"] + TINY)
    for f in FEATURE_SETS:
        for k in ("linear", "rbf"):
            for key in ("event_f1", "event_precision", "event_recall", "frame_f1", "event_f1_ov025", "event_f1_ov050"):
                assert 0.0 <= m[f"{f}_{k}_{key}"] <= 1.0
        assert f"viewpoint20_{f}_event_f1" in m
    for key in ("shake_event_f1", "online_event_f1", "online_latency_frames"):
        assert key in m
    assert m["n_persons"] == 3 and m["m"] == 3
    for png in ("svm_weights.png", "pr_curves.png", "viewpoint_change.png", "detections_example.png"):
        assert (run_dir / png).stat().st_size > 1000
    assert (run_dir / "nod_model.skops").exists()


def test_nod_detect_folder_with_manifest_then_apply(compose_cfg, tmp_path, folder):
    m, run_dir = _run(compose_cfg, tmp_path, ["experiment=nod_detect", f"data.root={folder}"] + TINY[2:]
                       + ["nod.feature_sets=[relrot_axisdist]", "nod.kernels=[rbf]", "nod.shake=false", "nod.online=false",
                          "nod.viewpoint_angles=[]", "nod.plots=false"])
    assert m["n_persons"] == 2 and m["n_sequences"] == 4 and m["n_folds"] == 2
    assert "relrot_axisdist_rbf_event_f1" in m
    a, apply_dir = _run(compose_cfg, tmp_path, ["experiment=nod_apply", f"nod.model={run_dir / 'nod_model.skops'}",
                                                f"nod.input={folder / 'p02.pose.csv'}"], "apply")
    out = apply_dir / "p02.gestures.csv"
    assert out.exists() and (apply_dir / "p02.detections.png").exists()
    assert a["n_detected_nods"] >= 1 and a["nod_event_f1"] > 0.3  # the model saw p02 in training


def test_cross_dataset(compose_cfg, tmp_path, folder):
    other = tmp_path / "other"
    write_dataset(other, generate_dataset(2, MotionConfig(duration_s=45.0, view_pitch_deg=(-30.0, -20.0)), seed=5))
    m, _ = _run(compose_cfg, tmp_path, ["experiment=nod_cross", f"nod.train_root={folder}", f"nod.test_root={other}",
                                        "nod.feature_sets=[relrot]", "nod.kernels=[linear]", "nod.primary_kernel=linear",
                                        "nod.grid.linear.C=[0.1]", "nod.viewpoint_angles=[]", "nod.cv=3",
                                        "nod.shake=false", "nod.online=false", "nod.save_model=false", "nod.plots=false"])
    assert m["protocol"] == "cross_dataset" and m["relrot_linear_event_f1"] > 0.3


def test_bad_input_exits_with_clear_error(compose_cfg, tmp_path, folder, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    lines = (folder / "p00.pose.csv").read_text().splitlines()
    cells = lines[10].split(",")
    cells[3] = "1.5"  # r00 = 1.5: not a rotation
    lines[10] = ",".join(cells)
    (bad / "x.pose.csv").write_text("\n".join(lines) + "\n")
    (bad / "x.gestures.csv").write_text("start_frame,end_frame,label,strength\n")
    (bad / "y.pose.csv").write_text((folder / "p01.pose.csv").read_text())
    (bad / "y.gestures.csv").write_text("start_frame,end_frame,label,strength\n")
    with pytest.raises(SystemExit) as e:
        _run(compose_cfg, tmp_path, ["experiment=nod_detect", f"data.root={bad}"], "bad")
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "x.pose.csv (row 11)" in err and "orthonormal" in err
    with pytest.raises(SystemExit):
        _run(compose_cfg, tmp_path, ["experiment=nod_synthetic", "nod.m=0"], "badcfg")
    assert "config value 'nod.m'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _run(compose_cfg, tmp_path, ["experiment=nod_detect"], "noroot")
    assert "data.root" in capsys.readouterr().err


def test_untracked_stretch_never_detected(folder):
    from nodgaze.posedata.pose_csv import read_pose_csv
    from nodgaze.nod.detector import NodDetector
    from nodgaze.nod.data import load_folder

    recs = load_folder(folder)
    det = NodDetector(kernel="linear", grid={"linear": {"C": [0.1]}}, cv=2, max_pos=300)
    det.fit([r.pose for r in recs], [r.gestures for r in recs])
    seq = read_pose_csv(folder / "p00.pose.csv")
    g = next(g for g in recs[0].gestures if g.label == "nod")
    seq.tracked[g.start_frame - 5:g.end_frame + 5] = False
    seq.R[~seq.tracked], seq.t[~seq.tracked] = np.nan, np.nan
    pred = det.predict(seq)
    assert not pred[~seq.tracked].any()


def test_apply_trains_from_folder(compose_cfg, tmp_path, folder):
    a, d = _run(compose_cfg, tmp_path, ["experiment=nod_apply", f"nod.train_root={folder}",
                                        f"nod.input={folder / 'p01.pose.csv'}", "nod.grid.rbf.C=[1.0]",
                                        "nod.grid.rbf.gamma=[0.01]", "nod.max_pos=300"], "apply_train")
    from nodgaze.posedata.pose_csv import read_gestures_csv

    events = read_gestures_csv(d / "p01.gestures.csv")
    assert len(events) == a["n_detected_nods"] + a["n_detected_shakes"] >= 1
    assert (d / "nod_model.skops").exists()


def test_generator_noise_preset(compose_cfg, tmp_path):
    """``nod.generator.noise`` picks the tracker-noise preset (headfusion = measured default, assumed)."""
    from nodgaze.core.errors import ConfigError
    from nodgaze.nod.tasks import synthetic_records

    base = ["nod.generator.n_persons=2", "nod.generator.duration_s=20", f"paths.cache_dir={tmp_path}"]
    cfg = compose_cfg("evaluate", ["experiment=nod_synthetic"] + base)
    assert cfg.nod.generator.noise == "headfusion"
    _, measured = synthetic_records(cfg)
    _, assumed = synthetic_records(compose_cfg("evaluate", ["experiment=nod_synthetic",
                                                            "nod.generator.noise=assumed"] + base))
    assert measured != assumed
    assert json.loads((assumed / "generator.json").read_text())["cfg"]["noise"]["rot_jitter_deg"] == 0.25
    assert json.loads((measured / "generator.json").read_text())["cfg"]["noise"]["lost_per_min"] == 0.0
    with pytest.raises(ConfigError, match="nod.generator.noise"):
        synthetic_records(compose_cfg("evaluate", ["experiment=nod_synthetic", "nod.generator.noise=kinect"] + base))


def test_crossgen_selects_trains_and_exports(compose_cfg, tmp_path):
    """nod_crossgen on two tiny settings: held-out-setting and person metrics, a selected decoder, a model."""
    m, run_dir = _run(compose_cfg, tmp_path, [
        "experiment=nod_crossgen", "nod.generator.n_persons=2", "nod.generator.duration_s=40",
        "nod.holdout_settings=[conversation,fps15]", "nod.person_folds=2", "nod.cv=2", "nod.max_pos=300",
        "nod.feature_sets=[relrot_axisdist]", "nod.kernels=[linear]", "nod.primary_kernel=linear",
        "nod.grid.linear.C=[0.1]", "nod.decoder_grid.smooth=[1,5]", "nod.decoder_grid.threshold_on=[0.0]",
        "nod.decoder_grid.threshold_off=[-0.5,0.0]", f"nod.export={tmp_path / 'export.skops'}"])
    for h in ("conversation", "fps15"):
        assert 0.0 <= m[f"holdout_{h}_relrot_axisdist_linear_event_f1"] <= 1.0
    assert m["setting_relrot_axisdist_linear_n_true_events"] > 5 and "person_relrot_axisdist_linear_event_f1" in m
    assert m["selected_setting_event_f1"] >= m["selected_setting_event_f1_before_decoder"] - 1e-12
    assert m["selected_smooth"] in (1, 5) and m["selected_threshold_off"] in (-0.5, 0.0)
    from nodgaze.nod.model_io import load_model

    b = load_model(tmp_path / "export.skops", bundle=True)
    assert b["detector"].smooth == m["selected_smooth"] and b["online"].causal
    assert b["info"]["trained_on"]["settings"] == ["conversation", "fps15"]


def test_crossgen_selects_among_svm_and_cnn(compose_cfg, tmp_path):
    """With nod.learned=[cnn] the temporal CNN is a candidate offline and online; the exported file holds
    exactly the selected ones (CNNs stored as plain weights, no pickle)."""
    m, run_dir = _run(compose_cfg, tmp_path, [
        "experiment=nod_crossgen", "nod.generator.n_persons=2", "nod.generator.duration_s=40",
        "nod.holdout_settings=[conversation,fps15]", "nod.person_folds=2", "nod.cv=2", "nod.max_pos=300",
        "nod.feature_sets=[relrot_axisdist]", "nod.kernels=[linear]", "nod.grid.linear.C=[0.1]",
        "nod.decoder_grid.smooth=[1,5]", "nod.decoder_grid.threshold_on=[0.0]",
        "nod.decoder_grid.threshold_off=[-0.5,0.0]", "nod.learned=[cnn]", "nod.cnn.epochs=3",
        f"nod.export={tmp_path / 'export.skops'}"], "crossgen_cnn")
    cands = {"svm": m["setting_relrot_axisdist_linear_tuned_event_f1"], "cnn": m["cnn_tuned_setting_event_f1"]}
    best = max(cands, key=cands.get)
    assert m["selected_setting_event_f1"] == pytest.approx(cands[best])
    assert m["selected_kernel"] == ("temporal_cnn" if best == "cnn" else "linear")
    on = {k: m[f"setting_online_{k}_tuned_event_f1"] for k in ("svm", "cnn")}
    assert m["online_selected"] == max(on, key=on.get)
    from nodgaze.nod.model_io import load_model

    b = load_model(tmp_path / "export.skops", bundle=True)
    assert b["detector"].kernel == m["selected_kernel"] and not b["detector"].causal
    assert b["online"].causal and (b["online"].kernel == "temporal_cnn_causal") == (m["online_selected"] == "cnn")
    assert list(b["detector"].classes_) == ["none", "nod", "shake"]


def test_nod_test_and_apply_default_to_the_shipped_model(compose_cfg, tmp_path, folder):
    import csv

    m, run_dir = _run(compose_cfg, tmp_path, ["experiment=nod_test", f"data.root={folder}"], "test")
    assert m["model_path"].endswith("nod_default.skops") and m["protocol"] == "test_only"
    for key in ("event_f1", "event_precision", "event_recall", "frame_f1", "shake_event_f1", "online_event_f1"):
        assert 0.0 <= m[key] <= 1.0
    assert m["event_f1"] > 0.5  # classic motion, never seen by the shipped model
    rows = list(csv.DictReader(open(run_dir / "per_file.csv")))
    assert [r["file"] for r in rows] == ["p00", "p01", "p02", "p03"]
    assert sum(int(r["nod_true"]) for r in rows) == m["n_true_events"]
    a, d = _run(compose_cfg, tmp_path, ["experiment=nod_apply", f"nod.input={folder / 'p02.pose.csv'}"], "apply_default")
    assert a["model_path"].endswith("nod_default.skops") and (d / "p02.gestures.csv").exists()
