"""Use a trained gaze model: ``model = nodgaze.gaze.load(ckpt)``, then ``model.predict(crops, head)``.

The checkpoint is read with ``torch.load(weights_only=True)``; it carries the net's kind and config and,
for CLGM nets, the CLGM artefact it was trained with (the decoder's buffers plus the artefact header:
config, version, key, correction maps). ``predict`` takes ``(N, 36, 60)`` eye crops (uint8 0-255 or float
0-1, grayscale, the crop of :func:`nodgaze.eyes.crop_eye`) and ``(N, 2)`` head pitch/yaw radians, and
returns gaze pitch/yaw ``(N, 2)`` radians (camera frame) and, for CLGM / MTL nets, the 17 landmarks
``(N, 17, 2)`` pixels.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.ao.quantization import fuse_modules

from nodgaze.core.checkpoints import read_checkpoint
from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.tensors import as_outputs, images_to_tensor, net_state_dict
from nodgaze.gaze.clgm import check_built_config
from nodgaze.gaze.nets import NETS

__all__ = ["load", "GazePredictor", "inference_net", "net_from_checkpoint"]


def inference_net(net: torch.nn.Module) -> torch.nn.Module:
    """An eval-mode copy of ``net`` for fast CPU inference: each conv-BN-ReLU of the encoder fused into one
    conv (``torch.ao.quantization.fuse_modules``, exact up to float rounding) and channels-last memory
    layout (about 2.4x faster on this CPU, docs/BENCHMARKS.md)."""
    net = copy.deepcopy(net).eval()
    enc = getattr(net, "encoder", None)
    if enc is not None:
        seq = enc.features
        groups = [[str(i), str(i + 1), str(i + 2)] for i, m in enumerate(seq) if isinstance(m, torch.nn.Conv2d)
                  and i + 2 < len(seq) and isinstance(seq[i + 1], torch.nn.BatchNorm2d)
                  and isinstance(seq[i + 2], torch.nn.ReLU)]
        if groups:
            fuse_modules(seq, groups, inplace=True)
    return net.to(memory_format=torch.channels_last)


@dataclass
class GazePredictor:
    """A loaded gaze net in eval mode (see :func:`load`)."""

    net: torch.nn.Module
    kind: str
    image_hw: tuple[int, int]
    clgm: dict | None
    path: str

    @torch.no_grad()
    def predict(self, eye_crops, head_pose, batch_size: int = 256) -> dict:
        """Gaze ``(N, 2)`` (and ``landmarks (N, 17, 2)`` for CLGM / MTL nets) of ``(N, H, W)`` crops."""
        x = np.asarray(eye_crops)
        if x.ndim == 2:
            x = x[None]
        if x.ndim != 3 or tuple(x.shape[1:]) != tuple(self.image_hw):
            raise ValueError(f"eye_crops must be (N, {self.image_hw[0]}, {self.image_hw[1]}) grayscale crops "
                             f"(nodgaze.eyes.crop_eye), got shape {x.shape}")
        x = images_to_tensor(x)
        h = np.asarray(head_pose, np.float32).reshape(-1, 2)
        if len(h) != len(x):
            raise ValueError(f"head_pose must be (N, 2) pitch/yaw radians for N = {len(x)} crops, got {h.shape}")
        gaze, lms = [], []
        for s in range(0, len(x), batch_size):
            img = x[s:s + batch_size].contiguous(memory_format=torch.channels_last)
            out = self.net(img, torch.from_numpy(h[s:s + batch_size]))
            out = as_outputs(out)
            gaze.append(out["gaze"].numpy())
            if out.get("landmarks") is not None:
                lms.append(out["landmarks"].numpy())
        res = {"gaze": np.concatenate(gaze)}
        if lms:
            res["landmarks"] = np.concatenate(lms)
        return res


def load(ckpt, expect_kind: str | None = None, expect_clgm: dict | None = None) -> GazePredictor:
    """Load a gaze checkpoint written by training (``<run>/checkpoints/best.ckpt``).

    ``expect_kind``: raise unless the net is of this kind (``clgm``, ``mtl``, ``baseline``, ``mpiigaze``);
    ``expect_clgm``: a CLGM config (``conf/clgm``) the checkpoint's artefact must have been built with.
    """
    path = Path(ckpt)
    ck = read_checkpoint(path)  # weights_only=True, the "nodgaze" section and its format checked
    meta = ck["nodgaze"]
    kind = meta.get("kind")
    if kind is None:
        raise DataError(path, f"a checkpoint of {meta.get('module')}, not of a gaze model")
    if kind not in NETS:
        raise DataError(path, f"checkpoint of an unknown net kind {kind!r}; known: {sorted(NETS)}")
    if expect_kind is not None and kind != expect_kind:
        raise DataError(path, f"checkpoint of a {kind!r} net, expected {expect_kind!r}")
    cfg = dict(meta.get("net") or {})
    state = net_state_dict(ck["state_dict"])
    if kind == "clgm":
        header = meta.get("clgm")
        if not header:
            raise DataError(path, "CLGM checkpoint without its CLGM artefact")
        if expect_clgm is not None:
            try:
                check_built_config(dict(header.get("config") or {}), dict(expect_clgm))
            except ConfigError as e:
                raise DataError(path, f"its CLGM artefact was built with other settings: {e}") from None
    net = NETS[kind](**cfg)
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as e:
        raise DataError(path, f"weights do not fit a {kind} net of the stored config ({str(e).splitlines()[0]})") from None
    if kind == "clgm":
        net.decoder.header = meta.get("clgm")
    return GazePredictor(net=inference_net(net), kind=kind, image_hw=tuple(cfg.get("image_hw", (36, 60))),
                         clgm=meta.get("clgm"), path=str(path))


def net_from_checkpoint(path: str) -> torch.nn.Module:
    """The trainable net of a gaze checkpoint (its kind, config and weights; a CLGM net with its artefact
    header): the initial state of a fine-tuning run (``model=clgm_finetune``). Not fused, train mode."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("model.net.path", f"no gaze checkpoint at {p}")
    load(p)  # the same checks as for inference (kind, artefact, weights fit the stored config)
    meta = read_checkpoint(p)["nodgaze"]
    net = NETS[meta["kind"]](**dict(meta.get("net") or {}))
    net.load_state_dict(net_state_dict(read_checkpoint(p)["state_dict"]))
    if meta["kind"] == "clgm":
        net.decoder.header = meta.get("clgm")
    return net
