"""The differentiable bilinear sampler of gaze redirection (thesis §6.4.2, eq. 6.2-6.3).

``warp(I, m)`` is eq. 6.2: ``I_dg(x, y) = sum_ij I(i, j) max(0, 1 - |i - m_x(x, y)|) max(0, 1 - |j - m_y(x, y)|)``
with the inverse warping field ``m = (m_x, m_y)`` in *pixel* coordinates of the input (x right, y
down), evaluated by ``torch.nn.functional.grid_sample`` (bilinear, ``align_corners=True`` so that pixel
``i`` sits at normalised ``2 i / (W - 1) - 1``). ``padding="zeros"`` is eq. 6.2 literally (pixels outside
the image weigh nothing); ``"border"`` (the default of the redirection net) repeats the edge instead,
so that a field pointing slightly outside does not darken the crop border.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def identity_field(batch: int, height: int, width: int, device=None, dtype=torch.float32) -> torch.Tensor:
    """``(B, 2, H, W)`` field mapping every output pixel to itself: channel 0 = x (column), 1 = y (row)."""
    ys = torch.arange(height, device=device, dtype=dtype)
    xs = torch.arange(width, device=device, dtype=dtype)
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    return torch.stack([gx, gy]).unsqueeze(0).expand(batch, 2, height, width)


def warp(image: torch.Tensor, field: torch.Tensor, padding: str = "border") -> torch.Tensor:
    """Eq. 6.2: sample ``image (B, C, H, W)`` at the pixel coordinates ``field (B, 2, H', W')``."""
    if field.ndim != 4 or field.shape[1] != 2 or field.shape[0] != image.shape[0]:
        raise ValueError(f"field must be (B, 2, H, W) with B = {image.shape[0]}, got {tuple(field.shape)}")
    h, w = image.shape[-2:]
    gx = 2.0 * field[:, 0] / max(w - 1, 1) - 1.0
    gy = 2.0 * field[:, 1] / max(h - 1, 1) - 1.0
    grid = torch.stack([gx, gy], dim=-1)
    return F.grid_sample(image, grid, mode="bilinear", padding_mode=padding, align_corners=True)
