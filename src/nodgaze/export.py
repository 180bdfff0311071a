"""Deploy a trained gaze network: ``python -m nodgaze.export ckpt=<best.ckpt> format=onnx [out=<file.onnx>]``.

Exports the nets of ``nodgaze.gaze`` from their training checkpoints (read safely, ``weights_only=True``):
Baseline, CLGM (with its geometric decoder, eq. 5.4-5.5, inside the graph: the head-pose rotation and the
projection of the CLGM shape are ONNX ops, the CLGM basis and mean are constants), MTL, the MPIIGaze net
and GazeNet (ch. 6). The graph is the eval-mode inference net of :func:`nodgaze.gaze.loading.inference_net`
(conv-BN fused), traced by ``torch.onnx.export`` (the TorchScript exporter, ``dynamo=False``: the dynamo
exporter needs onnxscript, not a dependency) at opset 17 with a dynamic batch axis:

- inputs ``image`` ``(N, 1, 36, 60)`` float32 in [0, 1] (the crop of :func:`nodgaze.eyes.crop_eye` / 255),
  ``head`` ``(N, 2)`` float32 head pitch/yaw radians (docs/conventions.md);
- outputs ``gaze`` ``(N, 2)`` pitch/yaw radians, and ``landmarks`` ``(N, 17, 2)`` pixels for CLGM / MTL.

The file's metadata (``metadata_props``) names the net kind, the checkpoint and its SHA-256, the nodgaze
version and the largest onnxruntime-vs-PyTorch difference measured at export (``check=true``, the default,
on random crops and head poses; the export fails when it exceeds ``atol``, default 1e-4).
Default output: ``<ckpt dir>/<ckpt stem>.onnx`` when the checkpoint lies under ``outputs/``, else
``outputs/export/<ckpt stem>.onnx`` — nothing is written outside ``outputs/`` unless ``out=`` says so.

Run the model with onnxruntime (docs/deployment.md)::

    import onnxruntime as ort
    sess = ort.InferenceSession("best.onnx", providers=["CPUExecutionProvider"])
    gaze, landmarks = sess.run(None, {"image": crops[:, None] / 255.0, "head": head})
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
import warnings

import numpy as np
import torch
from torch import nn

from nodgaze.core.cache import sha256_file
from nodgaze.core.checkpoints import read_checkpoint
from nodgaze.core.errors import ConfigError, DataError, NodgazeError
from nodgaze.core.paths import repo_root
from nodgaze.core.provenance import package_version
from nodgaze.core.tensors import as_outputs, net_state_dict
from nodgaze.gaze.gazenet import GazeNet
from nodgaze.gaze.loading import inference_net, load
from nodgaze.gaze.nets import NETS

__all__ = ["ExportedNet", "load_gaze_net", "export_net", "export_onnx", "onnx_session", "check_onnx", "main"]

FORMATS = ("onnx",)
OPSET = 17
GAZENET_CLASS = "nodgaze.gaze.gazenet.GazeNet"


@dataclass
class ExportedNet:
    """A gaze net rebuilt from a checkpoint: ``net`` in eval mode, its ``kind``, input size and outputs."""

    net: nn.Module
    kind: str
    image_hw: tuple[int, int]
    outputs: tuple[str, ...]
    path: Path


class _Graph(nn.Module):
    """What the ONNX graph computes: ``(image, head) -> gaze[, landmarks]`` as a tuple."""

    def __init__(self, net: nn.Module, outputs: tuple[str, ...]):
        super().__init__()
        self.net, self.outputs = net, outputs

    def forward(self, image: torch.Tensor, head: torch.Tensor):
        out = self.net(image, head)
        out = as_outputs(out)
        return tuple(out[k] for k in self.outputs)


def load_gaze_net(ckpt: str | Path) -> ExportedNet:
    """The net of a gaze checkpoint: the kinds :func:`nodgaze.gaze.load` reads (clgm, mtl, baseline,
    mpiigaze) and GazeNet (rebuilt from the model config the checkpoint carries). A file that is not
    a nodgaze gaze checkpoint raises :class:`DataError` naming it."""
    path = Path(ckpt)
    ck = read_checkpoint(path)  # DataError for a missing, foreign or unsafe file
    meta = ck["nodgaze"]
    if meta.get("kind") is not None:
        p = load(path)
        net = _unfused(p, ck, meta)
        outs = ("gaze", "landmarks") if p.kind in ("clgm", "mtl") else ("gaze",)
        return ExportedNet(net.eval(), p.kind, tuple(p.image_hw), outs, path)
    if meta.get("net_class") == GAZENET_CLASS:
        cfg = {k: v for k, v in dict((meta.get("model_config") or {}).get("net") or {}).items() if k != "_target_"}
        try:
            net = GazeNet(**cfg)
        except (TypeError, ValueError) as e:
            raise DataError(path, f"GazeNet checkpoint with an unusable net config {cfg} ({e})") from None
        state = net_state_dict(ck["state_dict"])
        try:
            net.load_state_dict(state, strict=True)
        except RuntimeError as e:
            raise DataError(path, f"weights do not fit GazeNet of the stored config ({str(e).splitlines()[0]})") from None
        return ExportedNet(net.eval(), "gazenet", tuple(cfg.get("image_hw", (36, 60))), ("gaze",), path)
    raise DataError(path, f"not a gaze network checkpoint: written by {meta.get('module')} (network "
                          f"{meta.get('net_class')}); exportable: clgm, mtl, baseline, mpiigaze, gazenet")


def _unfused(p, ck: dict, meta: dict) -> nn.Module:
    """The plain eval-mode net of a loaded predictor (its ``net`` is the fused inference copy): rebuilt
    from the same config and weights, so the export and the reference share nothing but the weights."""
    net = NETS[p.kind](**dict(meta.get("net") or {}))
    net.load_state_dict(net_state_dict(ck["state_dict"]), strict=True)
    if p.kind == "clgm":
        net.decoder.header = meta.get("clgm")
    return net.eval()


def default_out(ckpt: Path, outputs_dir: Path | None = None) -> Path:
    """``<ckpt dir>/<stem>.onnx`` for a checkpoint under ``outputs/``, else ``outputs/export/<stem>.onnx``."""
    outputs = (outputs_dir or repo_root() / "outputs").resolve()
    ck = ckpt.resolve()
    if outputs in ck.parents:
        return ck.with_suffix(".onnx")
    return outputs / "export" / f"{ckpt.stem}.onnx"


def _example(n: int, hw: tuple[int, int], seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random crops in [0, 1] and head poses within ±30°/±40° (the embedded set's ranges, docs/eyes.md)."""
    rng = np.random.default_rng(seed)
    img = rng.random((n, 1, *hw), dtype=np.float32)
    head = (rng.uniform(-1, 1, (n, 2)) * np.deg2rad([30.0, 40.0])).astype(np.float32)
    return img, head


def onnx_session(path: str | Path, threads: int | None = None):
    """An onnxruntime CPU session of an exported file."""
    # in function: optional dependency (deploy extra) (python -X importtime)
    import onnxruntime as ort

    so = ort.SessionOptions()
    if threads:
        so.intra_op_num_threads = int(threads)
    return ort.InferenceSession(str(path), sess_options=so, providers=["CPUExecutionProvider"])


@torch.no_grad()
def check_onnx(path: str | Path, exported: ExportedNet, n: int = 64, seed: int = 1) -> dict[str, float]:
    """Largest absolute difference per output between onnxruntime and the PyTorch net (eval mode) on ``n``
    random crops and head poses."""
    img, head = _example(n, exported.image_hw, seed)
    got = onnx_session(path).run(list(exported.outputs), {"image": img, "head": head})
    ref = _Graph(exported.net, exported.outputs)(torch.from_numpy(img), torch.from_numpy(head))
    return {k: float(np.abs(g - r.numpy()).max()) for k, g, r in zip(exported.outputs, got, ref)}


def export_net(ex: ExportedNet, out: str | Path, opset: int = OPSET) -> Path:
    """Trace ``ex.net`` (its fused inference copy) into ``out`` (module docstring: inputs, outputs, axes)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    graph = _Graph(inference_net(ex.net).to(memory_format=torch.contiguous_format), ex.outputs).eval()
    img, head = _example(2, ex.image_hw)
    axes = {"image": {0: "batch"}, "head": {0: "batch"}, **{k: {0: "batch"} for k in ex.outputs}}
    with warnings.catch_warnings():  # the TorchScript exporter's deprecation and tracer notes
        warnings.simplefilter("ignore")
        torch.onnx.export(graph, (torch.from_numpy(img), torch.from_numpy(head)), str(out), input_names=["image", "head"],
                          output_names=list(ex.outputs), dynamic_axes=axes, opset_version=int(opset), dynamo=False)
    return out


def export_onnx(ckpt: str | Path, out: str | Path | None = None, opset: int = OPSET, check: bool = True,
                atol: float = 1e-4) -> dict:
    """Export ``ckpt`` to ONNX (module docstring). Returns ``{"out", "kind", "outputs", "max_abs_diff"}``."""
    # in function: optional dependency (deploy extra); onnx adds ~1.6 s (python -X importtime)
    import onnx

    ex = load_gaze_net(ckpt)
    out = Path(out) if out else default_out(ex.path)
    if out.suffix != ".onnx":
        raise ConfigError("out", f"must name a .onnx file, got {out}")
    export_net(ex, out, opset)
    diff = check_onnx(out, ex) if check else {}
    if diff and max(diff.values()) > atol:
        raise DataError(out, f"onnxruntime differs from PyTorch by {diff} (> atol {atol})")
    model = onnx.load(str(out))
    onnx.checker.check_model(model)
    meta = {"nodgaze_kind": ex.kind, "nodgaze_version": package_version(), "source_checkpoint": str(ex.path),
            "source_checkpoint_sha256": sha256_file(ex.path), "inputs": "image (N,1,H,W) float [0,1]; head (N,2) pitch/yaw rad",
            "image_hw": json.dumps(list(ex.image_hw)), "outputs": ",".join(ex.outputs),
            "max_abs_diff_vs_torch": json.dumps(diff)}
    onnx.helper.set_model_props(model, meta)
    onnx.save(model, str(out))
    return {"out": str(out), "kind": ex.kind, "outputs": list(ex.outputs), "opset": int(opset), "max_abs_diff": diff}


def _parse(argv: list[str]) -> dict:
    keys = {"ckpt", "format", "out", "opset", "check", "atol"}
    args = {}
    for a in argv:
        k, sep, v = a.partition("=")
        if not sep or k not in keys:
            raise ConfigError(k if sep else a, f"arguments are key=value with keys {sorted(keys)}")
        args[k] = v
    if not args.get("ckpt"):
        raise ConfigError("ckpt", "give the checkpoint: ckpt=outputs/<task>/runs/<stamp>/checkpoints/best.ckpt")
    fmt = args.get("format", "onnx")
    if fmt not in FORMATS:
        raise ConfigError("format", f"must be one of {list(FORMATS)}, got {fmt!r}")
    return args


def main(argv: list[str] | None = None) -> int:
    """``python -m nodgaze.export ckpt=... [format=onnx] [out=...] [opset=17] [check=true] [atol=1e-4]``."""
    try:
        a = _parse(sys.argv[1:] if argv is None else argv)
        res = export_onnx(a["ckpt"], a.get("out"), int(a.get("opset", OPSET)),
                          a.get("check", "true").lower() not in ("false", "0", "no"), float(a.get("atol", 1e-4)))
    except NodgazeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
