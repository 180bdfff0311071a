"""The multitask loss (eq. 5.6), synthetic pretraining + the CLGM correction (§5.6.3), and loading a model."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from nodgaze.core.errors import DataError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.datamodule import GazeDataModule
from nodgaze.gaze.clgm import load_or_build
from nodgaze.gaze.losses import multitask_loss
from nodgaze.gaze.module import GazeModule
from nodgaze.gaze.nets import CLGMNet, MPIIGazeNet, MTLNet

ROOT = Path(__file__).resolve().parents[2]
SMALL_NET = dict(hidden=32, geo_hidden=16, channels=(4, 4, 8, 8), pool_after=(0, 2), dropout=0.0)


@pytest.fixture(scope="module")
def clgm(tmp_path_factory):
    return load_or_build(cache_dir=tmp_path_factory.mktemp("cache"), num_samples=200, seed=2)


def _samples(n_subjects, per, seed, landmarks: bool, names=None) -> GazeSamples:
    rng = np.random.default_rng(seed)
    n = n_subjects * per
    imgs = rng.integers(0, 255, (n, 36, 60), dtype=np.uint8)
    lm = rng.uniform(10, 40, (n, 17, 2)) if landmarks else None
    return GazeSamples(images=imgs, gaze=rng.uniform(-0.4, 0.4, (n, 2)), head=rng.uniform(-0.3, 0.3, (n, 2)),
                       subject=np.repeat(np.arange(n_subjects), per), landmarks=lm,
                       subject_names=names or [f"p{i}" for i in range(n_subjects)])


def test_loss_uses_landmarks_of_synthetic_and_gaze_of_real_only():
    pred_g = torch.zeros(4, 2, requires_grad=True)
    pred_l = torch.zeros(4, 17, 2, requires_grad=True)
    batch = {"gaze": torch.tensor([[0.1, 0.2]] * 4), "landmarks": torch.ones(4, 17, 2) * 3.0,
             "has_gaze": torch.tensor([True, True, False, False]),
             "has_landmarks": torch.tensor([False, False, True, True])}
    loss, parts = multitask_loss({"gaze": pred_g, "landmarks": pred_l}, batch, w_l=0.5, w_g=2.0)
    assert parts["gaze"].item() == pytest.approx(0.3) and parts["landmark"].item() == pytest.approx(np.hypot(3, 3))
    assert loss.item() == pytest.approx(2.0 * 0.3 + 0.5 * np.hypot(3, 3), rel=1e-5)
    loss.backward()
    assert (pred_g.grad[2:] == 0).all() and (pred_g.grad[:2] != 0).all()   # no gaze loss on synthetic samples
    assert (pred_l.grad[:2] == 0).all() and (pred_l.grad[2:] != 0).all()   # no landmark loss on real samples


def test_nets_shapes(clgm):
    x, h = torch.rand(5, 1, 36, 60), torch.zeros(5, 2)
    out = CLGMNet(clgm, **SMALL_NET)(x, h)
    assert out["gaze"].shape == (5, 2) and out["landmarks"].shape == (5, 17, 2) and out["alpha"].shape == (5, 36)
    # zero-initialised last layers: the untrained net outputs the CLGM mean shape at s0, t0
    torch.testing.assert_close(out["scale"], torch.full((5,), float(clgm.scale0)))
    assert 10 < out["landmarks"][..., 0].mean() < 50 and 5 < out["landmarks"][..., 1].mean() < 31
    assert MTLNet(hidden=16, channels=(4, 4, 8, 8))(x, h)["landmarks"].shape == (5, 17, 2)
    assert MPIIGazeNet()(x, h).shape == (5, 2)


def _module(clgm):
    return GazeModule(CLGMNet(clgm, **SMALL_NET), optimizer=lambda params: torch.optim.Adam(params, lr=1e-3),
                      w_l=0.05)


def test_correction_is_fitted_on_training_subjects_only(clgm, monkeypatch, tmp_path):
    import nodgaze.gaze.pretrain as pretrain

    seen = {}
    real_fit = pretrain.fit_linear_maps

    def spy(pred, true, subjects, names):
        seen["names"] = sorted({names[int(s)] for s in subjects})
        seen["n"] = len(subjects)
        return real_fit(pred, true, subjects, names)

    monkeypatch.setattr(pretrain, "fit_linear_maps", spy)
    dm = GazeDataModule(source=lambda: _samples(6, 20, 0, landmarks=True), val_subjects=1, test_subjects=2,
                        batch_size=16, synthetic=lambda: _samples(1, 64, 1, landmarks=True, names=["syn"]), mix=True)
    model = _module(clgm)
    before = model.net.decoder.mean.clone()
    import lightning as L

    trainer = L.Trainer(accelerator="cpu", logger=False, enable_checkpointing=False, default_root_dir=tmp_path)
    m = pretrain.pretrain_on_synthetic(model, dm, trainer, epochs=1, correct=True)
    train, val, test = (dm.split_subject_names[k] for k in ("train", "val", "test"))
    assert seen["names"] == sorted(train) and seen["n"] == 20 * len(train)
    assert not set(seen["names"]) & (set(val) | set(test))
    assert m["correction/num_subjects"] == len(train) and "pretrain/test_angular_error_deg" in m
    # the decoder now holds the corrected CLGM (eq. 5.7), which the checkpoint will carry
    assert not torch.equal(before, model.net.decoder.mean)
    assert model.net.decoder.header["meta"]["correction_subjects"] == sorted(train)


@pytest.fixture(scope="module")
def trained_ckpt(clgm, tmp_path_factory):
    """A CLGM model trained one epoch by Lightning with a checkpoint callback, and its checkpoint path."""
    import lightning as L
    from lightning.pytorch.callbacks import ModelCheckpoint

    tmp = tmp_path_factory.mktemp("ckpt")
    dm = GazeDataModule(source=lambda: _samples(4, 16, 0, landmarks=True), val_subjects=1, test_subjects=1,
                        batch_size=16)
    model = _module(clgm)
    cb = ModelCheckpoint(dirpath=tmp, filename="best", monitor="val/angular_error_deg")
    trainer = L.Trainer(max_epochs=1, accelerator="cpu", logger=False, callbacks=[cb], enable_progress_bar=False,
                        enable_model_summary=False, default_root_dir=tmp)
    trainer.fit(model, dm)
    model.load_state_dict(torch.load(tmp / "best.ckpt", weights_only=True)["state_dict"])
    return model, tmp / "best.ckpt"


def test_load_predicts_like_the_trained_model_and_rejects_bad_input(trained_ckpt, tmp_path):
    import nodgaze.gaze

    model, ckpt = trained_ckpt
    m = nodgaze.gaze.load(ckpt)
    crops = np.random.default_rng(3).integers(0, 255, (7, 36, 60), dtype=np.uint8)
    head = np.full((7, 2), 0.1, np.float32)
    out = m.predict(crops, head)
    model.eval()
    with torch.no_grad():
        ref = model(torch.from_numpy(crops[:, None].astype(np.float32) / 255), torch.from_numpy(head))
    np.testing.assert_allclose(out["gaze"], ref["gaze"].numpy(), atol=1e-5)
    assert out["landmarks"].shape == (7, 17, 2) and m.clgm["config"]["num_samples"] == 200

    with pytest.raises(ValueError, match=r"eye_crops must be \(N, 36, 60\)"):
        m.predict(np.zeros((2, 72, 120), np.uint8), np.zeros((2, 2)))
    with pytest.raises(DataError, match="expected 'mtl'"):
        nodgaze.gaze.load(ckpt, expect_kind="mtl")
    with pytest.raises(DataError, match="CLGM artefact was built with other settings.*num_samples"):
        nodgaze.gaze.load(ckpt, expect_clgm={"num_samples": 5000, "seed": 2})
    other = tmp_path / "other.ckpt"
    torch.save({"state_dict": {"w": torch.zeros(1)}, "epoch": 0}, other)
    with pytest.raises(DataError, match=r"other\.ckpt: not a nodgaze checkpoint"):
        nodgaze.gaze.load(other)


def _run(args, cwd):
    return subprocess.run([sys.executable, str(ROOT / "train.py"), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=900)


def test_utmultiview_without_data_root_stops_at_once(tmp_path):
    r = _run([f"hydra.run.dir={tmp_path / 'x'}", "experiment=clgm_utmultiview", f"data.root={tmp_path / 'none'}"],
             tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    for needle in ("UTMultiview dataset", "data/README.md", "s00/{test,synth}/000_left.csv",
                   "python train.py experiment=clgm_synthetic"):
        assert needle in r.stderr, r.stderr[-2000:]


def test_clgm_utmultiview_end_to_end(tmp_path):
    sys.path.insert(0, str(ROOT / "tests" / "data"))
    from writers import write_utmultiview

    root = tmp_path / "UTMultiview"
    people = ("s00", "s01", "s02")
    write_utmultiview(root, people=people, folder="synth", groups=2, rows=4)
    write_utmultiview(root, people=people, folder="test", groups=2, rows=4)
    run = tmp_path / "run"
    r = _run([f"hydra.run.dir={run}", "experiment=crtclgm_utmultiview", f"data.root={root}", "data.fold=0",
              f"paths.cache_dir={tmp_path / 'cache'}", "data.synthetic.samples_per_subject=48", "data.batch_size=8",
              "clgm.num_samples=120", "trainer.max_epochs=1", "pretrain.epochs=1", "callbacks.rich_progress_bar=null",
              "model.net.channels=[4,4,8,8]", "model.net.hidden=16"], tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((run / "metrics.json").read_text())
    assert m["num_test_subjects"] == 1 and m["num_train_subjects"] == 1 and m["num_val_subjects"] == 1
    assert 0 < m["test/angular_error_deg"] < 90 and m["test/num_samples"] == 16  # 2 groups x 2 eyes x 4 rows
    assert m["correction/num_subjects"] == 1
    assert len(json.loads((run / "clgm_correction.json").read_text())) == 1
    import nodgaze.gaze

    model = nodgaze.gaze.load(run / "checkpoints" / "best.ckpt", expect_kind="clgm")
    assert model.clgm["meta"]["corrected"]
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tensorboard"))
    acc.Reload()
    assert {"clgm/modes", "val/gaze_samples", "test/gaze_samples", "test/per_subject_error"} <= set(acc.Tags()["images"])
    assert json.loads((run / "per_subject.json").read_text()).keys() == {"s00"}  # fold 0 tests the first third


def test_max_normalised_error():
    from nodgaze.gaze.tasks import max_normalised_error

    pred = np.array([[0.0, 0.0], [3.0, 4.0], [1.0, 0.0], [0.0, 0.0]])
    true = np.zeros((4, 2))
    # image 0: eyes err 0 and 5 px, inter-ocular 100 -> 0.05; image 1: 1 px and 0 px, 10 -> 0.1
    d = max_normalised_error(pred, true, np.array([0, 0, 1, 1]), np.array([100.0, 100.0, 10.0, 10.0]))
    np.testing.assert_allclose(d, [0.05, 0.1])


def test_iris_gi4e_end_to_end(trained_ckpt, tmp_path, shared_dir):
    """python evaluate.py experiment=iris_gi4e on a GI4E-format folder of a real face (dlib's eye crops, the
    default) and a face-less image (a dlib miss, counted); the metric recomputed here from the model."""
    sys.path.insert(0, str(ROOT / "tests" / "data"))
    from writers import write_gi4e_faces

    import nodgaze.gaze
    from nodgaze.data.gi4e import read_gi4e_eyes

    _, ckpt = trained_ckpt
    root = tmp_path / "GI4E"
    w = write_gi4e_faces(root, shared_dir, shift=(1.0, 0.5))
    run = tmp_path / "iris"
    r = subprocess.run([sys.executable, str(ROOT / "evaluate.py"), "experiment=iris_gi4e", f"data.root={root}",
                        f"ckpt_path={ckpt}", f"hydra.run.dir={run}", f"paths.cache_dir={tmp_path / 'cache'}"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((run / "metrics.json").read_text())
    assert m["iris/model_kind"] == "clgm" and m["iris/crop_from"] == "dlib" and "dlib 68-point" in m["iris/detector"]
    assert m["dlib_miss_count"] == 1 and m["iris/dlib_missed"] == "002_01.png"
    assert m["iris/num_images"] == 2 and m["iris/num_faces_found"] == 1
    # the error in image pixels, over the labelled inter-ocular distance, worse eye of the face
    e = read_gi4e_eyes(root, crop_from="dlib")
    pred = nodgaze.gaze.load(ckpt).predict(e.crops, np.zeros((2, 2), np.float32))["landmarks"][:, 16]
    err = np.linalg.norm(e.to_image(pred) - w["labels"][[4, 1]], axis=1)
    d = err.max() / np.linalg.norm(w["labels"][1] - w["labels"][4])
    assert m["iris/d_eye_mean"] == pytest.approx(d, rel=1e-4)
    assert m["iris/error_px_image"] == pytest.approx(err.mean(), rel=1e-4)
    for t in (0.05, 0.1, 0.25):  # the missed face fails every threshold
        assert m[f"iris/d_eye_le_{t:g}_pct"] == (50.0 if d <= t else 0.0)


def test_iris_gi4e_from_the_labelled_corners(trained_ckpt, tmp_path):
    """data.source.reader.crop_from=labels: the labelled corners place the crops; no dlib, no miss."""
    sys.path.insert(0, str(ROOT / "tests" / "data"))
    from writers import write_gi4e

    from nodgaze.configs import compose
    from nodgaze.gaze.tasks import evaluate_iris

    _, ckpt = trained_ckpt
    root = tmp_path / "GI4E"
    write_gi4e(root, names=("001_01.png", "001_02.png", "002_01.png"))
    cfg = compose("evaluate", ["experiment=iris_gi4e", f"data.root={root}", f"ckpt_path={ckpt}",
                               "data.source.reader.crop_from=labels", f"paths.cache_dir={tmp_path / 'cache'}"],
                  output_dir=tmp_path / "run")
    m = evaluate_iris(cfg, None)
    assert m["iris/num_images"] == 3 and m["dlib_miss_count"] == 0 and m["iris/crop_from"] == "labels"
    assert 0 <= m["iris/d_eye_le_0.05_pct"] <= m["iris/d_eye_le_0.1_pct"] <= m["iris/d_eye_le_0.25_pct"] <= 100
    # image error = crop error scaled to the image (eye width 40 px = 30 crop px); normalised by the
    # inter-ocular distance (190 px) for the worse eye of each face: its mean is at least the mean error's
    assert m["iris/error_px_image"] == pytest.approx(m["iris/error_px"] * 40 / 30, rel=1e-3)
    assert m["iris/d_eye_mean"] >= 0.99 * m["iris/error_px_image"] / 190


def test_readme_example_runs(trained_ckpt):
    """The README's three-line example, executed on a trained checkpoint."""
    import re

    _, ckpt = trained_ckpt
    text = (ROOT / "README.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "nodgaze.gaze.load(" in b)
    code = re.sub(r'load\("[^"]+"\)', f'load("{ckpt}")', block)
    env = {"eye_crops_36x60": np.zeros((3, 36, 60), np.uint8), "head_pose": np.zeros((3, 2), np.float32)}
    exec(compile(code, "README.md", "exec"), env)  # noqa: S102 - our own documentation
    assert env["out"]["gaze"].shape == (3, 2) and env["out"]["landmarks"].shape == (3, 17, 2)


def test_iris_synthetic(trained_ckpt, tmp_path):
    """experiment=iris_synthetic: single eyes of the embedded test subjects, error over two eye widths."""
    from nodgaze.configs import compose
    from nodgaze.gaze.tasks import evaluate_iris

    _, ckpt = trained_ckpt
    cfg = compose("evaluate", ["experiment=iris_synthetic", f"ckpt_path={ckpt}", "data.source.num_subjects=4",
                               "data.source.samples_per_subject=3", "data.val_subjects=1", "data.test_subjects=2",
                               f"data.root={tmp_path / 'synth'}"], output_dir=tmp_path / "run")
    m = evaluate_iris(cfg, None)
    assert m["iris/num_images"] == 6 and m["iris/error_px"] > 0
    # d = crop error / (2 x crop eye width = 2 x 30 px at eye_width_frac 0.5): its mean is error_px / ~60
    assert m["iris/d_eye_mean"] == pytest.approx(m["iris/error_px"] / 60.0, rel=0.25)
