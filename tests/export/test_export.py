"""``python -m nodgaze.export``: each gaze net from a real (briefly trained) Lightning checkpoint to ONNX;
onnxruntime gives the PyTorch outputs to 1e-4 on random crops and head poses; bad files are clear errors."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch

from nodgaze.core.errors import DataError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.datamodule import GazeDataModule
from nodgaze.export import default_out, export_onnx, load_gaze_net, main, onnx_session

ATOL = 1e-4


def _samples():
    rng = np.random.default_rng(0)
    n = 3 * 16
    return GazeSamples(images=rng.integers(0, 255, (n, 36, 60), dtype=np.uint8), gaze=rng.uniform(-0.4, 0.4, (n, 2)),
                       head=rng.uniform(-0.3, 0.3, (n, 2)), subject=np.repeat(np.arange(3), 16),
                       landmarks=rng.uniform(10, 40, (n, 17, 2)))


def _nets(clgm):
    from nodgaze.gaze.gazenet import GazeNet, GazeNetModule
    from nodgaze.gaze.module import GazeModule, GazeRegressionModule
    from nodgaze.gaze.nets import BaselineGazeNet, CLGMNet, MPIIGazeNet, MTLNet

    small = dict(hidden=32, channels=(4, 4, 8, 8), pool_after=(0, 2), dropout=0.0)
    opt = functools.partial(torch.optim.Adam, lr=1e-2)
    return {
        "baseline": (GazeRegressionModule(BaselineGazeNet(**small), opt), {}),
        "clgm": (GazeModule(CLGMNet(clgm=clgm, geo_hidden=16, **small), opt, w_l=0.05), {}),
        "mtl": (GazeModule(MTLNet(**small), opt, w_l=0.05), {}),
        "mpiigaze": (GazeRegressionModule(MPIIGazeNet(hidden=32), opt), {}),
        "gazenet": (GazeNetModule(GazeNet(width=0.0625, hidden=32), opt),
                    {"net": {"_target_": "nodgaze.gaze.gazenet.GazeNet", "width": 0.0625, "hidden": 32}}),
    }


@pytest.fixture(scope="module")
def ckpts(tmp_path_factory):
    """One checkpoint per net, written by Lightning after a few training steps (the provenance callback on)."""
    import lightning as L

    from nodgaze.core.checkpoints import CheckpointProvenance
    from nodgaze.gaze.clgm import load_or_build

    tmp = tmp_path_factory.mktemp("export")
    clgm = load_or_build(cache_dir=tmp / "cache", num_samples=200, seed=2)
    out = {}
    for kind, (module, model_cfg) in _nets(clgm).items():
        L.seed_everything(0)
        dm = GazeDataModule(source=_samples, val_subjects=1, test_subjects=1, batch_size=8)
        tr = L.Trainer(max_steps=3, accelerator="cpu", logger=False, enable_checkpointing=False,
                       enable_progress_bar=False, enable_model_summary=False, limit_val_batches=0,
                       callbacks=[CheckpointProvenance(model_cfg)], default_root_dir=tmp)
        tr.fit(module, dm)
        tr.save_checkpoint(tmp / f"{kind}.ckpt")
        out[kind] = tmp / f"{kind}.ckpt"
    return out


@pytest.mark.parametrize("kind", ["baseline", "clgm", "mtl", "mpiigaze", "gazenet"])
def test_onnxruntime_matches_pytorch(ckpts, kind, tmp_path):
    res = export_onnx(ckpts[kind], out=tmp_path / f"{kind}.onnx")
    assert res["kind"] == kind and max(res["max_abs_diff"].values()) <= ATOL
    ex = load_gaze_net(ckpts[kind])
    assert not ex.net.training
    rng = np.random.default_rng(7)
    crops = rng.integers(0, 256, (37, 36, 60), dtype=np.uint8)  # another batch size than the traced one
    head = (rng.uniform(-1, 1, (37, 2)) * np.deg2rad([30, 40])).astype(np.float32)
    sess = onnx_session(res["out"])
    assert [i.name for i in sess.get_inputs()] == ["image", "head"]
    got = dict(zip(res["outputs"], sess.run(None, {"image": (crops[:, None] / 255.0).astype(np.float32), "head": head})))
    with torch.no_grad():
        ref = ex.net(torch.from_numpy((crops[:, None] / 255.0).astype(np.float32)), torch.from_numpy(head))
    ref = ref if isinstance(ref, dict) else {"gaze": ref}
    assert got["gaze"].shape == (37, 2)
    np.testing.assert_allclose(got["gaze"], ref["gaze"].numpy(), atol=ATOL, rtol=0)
    assert float(np.abs(got["gaze"]).max()) > 1e-3  # a real prediction, not zeros
    if kind in ("clgm", "mtl"):
        assert got["landmarks"].shape == (37, 17, 2)
        np.testing.assert_allclose(got["landmarks"], ref["landmarks"].numpy(), atol=ATOL, rtol=0)
    if kind != "gazenet":  # the same numbers as the library's predictor (nodgaze.gaze.load)
        import nodgaze.gaze

        pred = nodgaze.gaze.load(ckpts[kind]).predict(crops, head)
        np.testing.assert_allclose(got["gaze"], pred["gaze"], atol=ATOL, rtol=0)
    import onnx

    props = {p.key: p.value for p in onnx.load(res["out"]).metadata_props}
    assert props["nodgaze_kind"] == kind and len(props["source_checkpoint_sha256"]) == 64


def test_clgm_decoder_is_in_the_graph(ckpts, tmp_path):
    """The geometric decoder's rotation R(h) (sin/cos of the head pose) is computed inside the graph."""
    import onnx

    res = export_onnx(ckpts["clgm"], out=tmp_path / "clgm.onnx")
    ops = {n.op_type for n in onnx.load(res["out"]).graph.node}
    assert {"Sin", "Cos", "MatMul"} <= ops or {"Sin", "Cos", "Einsum"} <= ops
    # changing only the head pose changes the landmarks (the decoder rotates the CLGM shape)
    sess = onnx_session(res["out"])
    img = np.full((2, 1, 36, 60), 0.5, np.float32)
    _, lm = sess.run(None, {"image": img, "head": np.array([[0.0, 0.0], [0.0, 0.5]], np.float32)})
    assert np.abs(lm[0] - lm[1]).max() > 0.5


def test_wrong_checkpoint_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(DataError, match=r"bad\.ckpt: not a readable PyTorch checkpoint"):
        load_gaze_net(bad)
    other = tmp_path / "other.ckpt"
    torch.save({"state_dict": {}, "nodgaze": {"format": 1, "module": "x.RedirectionModule", "net_class": "x.Net"}}, other)
    with pytest.raises(DataError, match=r"other\.ckpt: not a gaze network checkpoint"):
        load_gaze_net(other)
    assert main([f"ckpt={tmp_path / 'missing.ckpt'}"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err
    assert main(["ckpt=x.ckpt", "format=tflite"]) == 2 and "format" in capsys.readouterr().err
    assert main(["format=onnx"]) == 2 and "ckpt" in capsys.readouterr().err


def test_default_output_stays_under_outputs(tmp_path):
    outputs = tmp_path / "outputs"
    inside = outputs / "train" / "runs" / "x" / "checkpoints" / "best.ckpt"
    inside.parent.mkdir(parents=True)
    assert default_out(inside, outputs) == inside.resolve().with_suffix(".onnx")
    assert default_out(tmp_path / "elsewhere" / "best.ckpt", outputs) == outputs.resolve() / "export" / "best.onnx"


def test_cli(ckpts, tmp_path, capsys):
    out = tmp_path / "b.onnx"
    assert main([f"ckpt={ckpts['baseline']}", "format=onnx", f"out={out}"]) == 0
    assert out.stat().st_size > 10_000 and '"kind": "baseline"' in capsys.readouterr().out
