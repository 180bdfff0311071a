"""The one image-to-tensor convention of the gaze networks, and the one output convention.

Every gaze net reads ``(N, C, H, W)`` float32 images in [0, 1] (a uint8 image / 255; grayscale crops get
C = 1, RGB images are moved channels-first) and returns either the gaze ``(N, 2)`` or a dict with at least
``"gaze"`` (CLGM and MTL nets add ``"landmarks"``). The DataModule, the adapters, the predictor of
``nodgaze.gaze.load`` and the ONNX export all convert through these functions.
"""

from __future__ import annotations

import numpy as np
import torch

from nodgaze.core.samples import GazeSamples

__all__ = ["images_to_tensor", "as_tensors", "as_outputs", "net_state_dict"]


def images_to_tensor(images) -> torch.Tensor:
    """``(N, H, W)`` grayscale or ``(N, H, W, 3)`` RGB images (uint8 0-255, or float already in [0, 1]) as a
    contiguous ``(N, C, H, W)`` float32 tensor in [0, 1]."""
    x = np.asarray(images)
    x = x.astype(np.float32) / 255.0 if x.dtype == np.uint8 else x.astype(np.float32, copy=False)
    x = x[:, None] if x.ndim == 3 else x.transpose(0, 3, 1, 2)
    return torch.from_numpy(np.ascontiguousarray(x))


def as_tensors(samples: GazeSamples) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(images (N, C, H, W) in [0, 1], head (N, 2), gaze (N, 2))`` float32 tensors of ``samples``."""
    return images_to_tensor(samples.images), torch.from_numpy(samples.head), torch.from_numpy(samples.gaze)


def as_outputs(out) -> dict:
    """A net's output as a dict: a bare tensor is the gaze."""
    return out if isinstance(out, dict) else {"gaze": out}


def net_state_dict(state_dict: dict, prefix: str = "net.") -> dict:
    """The weights of a LightningModule's sub-module ``prefix`` (``"net."``) with the prefix removed."""
    return {k[len(prefix):]: v for k, v in state_dict.items() if k.startswith(prefix)}
