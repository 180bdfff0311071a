"""The gaze redirection network R_theta(I, dg, h) (thesis §6.4.2, eq. 6.1; appendix A2).

Three branches, a bottleneck and a decoder to a 2-channel inverse warping field:

- image branch (:attr:`RedirectionNet.image_encoder`): conv3x3 layers, two of stride 2, 36x60 -> 9x15,
  ``channels * 4`` feature maps; its two full/half-resolution maps also feed the decoder (skips);
- head-pose branch (:attr:`head_branch`) and redirection-angle branch (:attr:`dg_branch`): two FC
  layers each on (pitch, yaw) (radians, scaled to tens of degrees), tiled over the 9x15 grid;
- bottleneck: the three features stacked on the channel axis and mixed by a 1x1 conv;
- decoder: two (upsample x2, conv3x3) stages back to 36x60, then a conv to 2 channels, the per-pixel
  offset ``(dx, dy)`` in pixels; the field is ``identity + offset`` (eq. 6.1's ``m_x, m_y``). The last
  conv starts at zero, so an untrained net redirects nothing.

The thesis's figure A2 gives the layout (three branches, stacked bottleneck, decoder); layer widths
here are ours (``channels``, ``cond_features``), small enough for CPUs. Parameter groups for the
domain adaptation of §6.4.3: :meth:`image_encoder_parameters`, :meth:`condition_parameters` (head pose
and dg branches), :meth:`decoder_parameters` (bottleneck and decoder).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from nodgaze.redirection.sampler import identity_field, warp
from nodgaze.core.constraints import Interval, Options

ANGLE_SCALE = 180.0 / math.pi / 10.0  # radians -> tens of degrees (inputs of order 1)


def _conv(c_in: int, c_out: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1), nn.LeakyReLU(0.2, inplace=True))


class ImageEncoder(nn.Module):
    """Image branch: full-resolution, half and quarter-resolution feature maps."""

    def __init__(self, in_channels: int = 1, channels: int = 16):
        super().__init__()
        c = channels
        self.stage1 = nn.Sequential(_conv(in_channels, c), _conv(c, c))
        self.stage2 = _conv(c, 2 * c, stride=2)
        self.stage3 = nn.Sequential(_conv(2 * c, 4 * c, stride=2), _conv(4 * c, 4 * c))

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        f1 = self.stage1(image)
        f2 = self.stage2(f1)
        return f1, f2, self.stage3(f2)


def _branch(features: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(2, features), nn.LeakyReLU(0.2, inplace=True), nn.Linear(features, features),
                         nn.LeakyReLU(0.2, inplace=True))


class RedirectionNet(nn.Module):
    """``forward(image, dg, head) -> field (B, 2, H, W)`` in input pixel coordinates (eq. 6.1).

    :meth:`redirect` applies the field with the bilinear sampler (eq. 6.3) and returns both.
    """

    _parameter_constraints = {"in_channels": Interval(1, 16), "channels": Interval(1, 4096),
                              "cond_features": Interval(1, 4096), "padding": Options(("border", "zeros"))}

    def __init__(self, in_channels: int = 1, channels: int = 16, cond_features: int = 16,
                 padding: str = "border"):
        super().__init__()
        if padding not in ("border", "zeros"):
            raise ValueError(f"padding must be 'border' or 'zeros', got {padding!r}")
        c = int(channels)
        self.padding = padding
        self.image_encoder = ImageEncoder(in_channels, c)
        self.head_branch = _branch(cond_features)
        self.dg_branch = _branch(cond_features)
        self.bottleneck = nn.Sequential(nn.Conv2d(4 * c + 2 * cond_features, 4 * c, 1), nn.LeakyReLU(0.2, inplace=True))
        self.up1 = _conv(4 * c + 2 * c, 2 * c)
        self.up2 = _conv(2 * c + c, c)
        self.to_field = nn.Conv2d(c, 2, 3, padding=1)
        nn.init.zeros_(self.to_field.weight)
        nn.init.zeros_(self.to_field.bias)

    # --- parameter groups (thesis §6.4.3) ---
    def image_encoder_parameters(self, part: str = "all"):
        """The image branch's parameters: ``all``, or ``deep`` (the quarter-resolution stage that feeds the
        bottleneck only; the full/half-resolution stages, whose maps skip into the decoder, left out)."""
        if part == "all":
            return list(self.image_encoder.parameters())
        if part == "deep":
            return list(self.image_encoder.stage3.parameters())
        raise ValueError(f"part must be 'all' or 'deep', got {part!r}")

    def condition_parameters(self):
        return list(self.head_branch.parameters()) + list(self.dg_branch.parameters())

    def decoder_parameters(self):
        return [p for m in (self.bottleneck, self.up1, self.up2, self.to_field) for p in m.parameters()]

    def forward(self, image: torch.Tensor, dg: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        f1, f2, f3 = self.image_encoder(image)
        b, _, h3, w3 = f3.shape
        cond = torch.cat([self.head_branch(head * ANGLE_SCALE), self.dg_branch(dg * ANGLE_SCALE)], dim=1)
        z = self.bottleneck(torch.cat([f3, cond[:, :, None, None].expand(b, cond.shape[1], h3, w3)], dim=1))
        z = F.interpolate(z, size=f2.shape[-2:], mode="bilinear", align_corners=False)
        z = self.up1(torch.cat([z, f2], dim=1))
        z = F.interpolate(z, size=f1.shape[-2:], mode="bilinear", align_corners=False)
        z = self.up2(torch.cat([z, f1], dim=1))
        offset = self.to_field(z)
        h, w = image.shape[-2:]
        return identity_field(b, h, w, image.device, image.dtype) + offset

    def redirect(self, image: torch.Tensor, dg: torch.Tensor, head: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(I o R(I, dg, h), field)`` (eq. 6.3)."""
        field = self(image, dg, head)
        return warp(image, field, self.padding), field
