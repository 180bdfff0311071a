"""Pictures of gaze redirection: a Δg ladder grid (thesis Fig. 6.5) and warp-field pictures."""

from __future__ import annotations

import cv2
import numpy as np
import torch

from nodgaze.core.viz import image_grid

from nodgaze.redirection.sampler import identity_field


def _u8(img: torch.Tensor) -> np.ndarray:
    a = img.detach().cpu().numpy()
    a = a[0] if a.shape[0] == 1 else a.transpose(1, 2, 0)
    return (np.clip(a, 0, 1) * 255).astype(np.uint8)


@torch.no_grad()
def redirection_grid(net, images: torch.Tensor, heads: torch.Tensor, ladder_deg, scale: int = 3) -> np.ndarray:
    """Rows: an original (first column) then its redirections by each ``(dpitch, dyaw)`` of ``ladder_deg``.

    Returns an RGB uint8 picture, ``scale`` times enlarged, white gaps (``nodgaze.core.viz.image_grid``).
    """
    was_training = net.training
    net.eval()
    tiles = []
    ladder = torch.tensor(np.radians(np.asarray(ladder_deg, dtype=np.float32)).reshape(-1, 2))
    for img, head in zip(images, heads):
        tiles.append(_u8(img))
        x = img[None].expand(len(ladder), *img.shape)
        out, _ = net.redirect(x, ladder.to(img), head[None].expand(len(ladder), 2))
        tiles.extend(_u8(o) for o in out)
    net.train(was_training)
    return image_grid(tiles, ncols=len(ladder) + 1, scale=scale)[..., ::-1].copy()  # BGR -> RGB


def field_picture(field: torch.Tensor, max_px: float = 3.0, scale: int = 3) -> np.ndarray:
    """The offset of an inverse warping field ``(2, H, W)`` as colour (hue = direction, value = length).

    Length ``max_px`` pixels or more is full brightness. RGB uint8, ``scale`` times enlarged.
    """
    f = field.detach().cpu()
    off = (f - identity_field(1, f.shape[-2], f.shape[-1])[0]).numpy()
    ang = (np.degrees(np.arctan2(off[1], off[0])) % 360) / 2
    mag = np.clip(np.hypot(off[0], off[1]) / max_px, 0, 1) * 255
    hsv = np.stack([ang, np.full_like(ang, 255), mag], -1).astype(np.uint8)
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    return np.repeat(np.repeat(rgb, scale, 0), scale, 1)


LADDER_DEG = [(0, -15), (0, -10), (0, -5), (0, 5), (0, 10), (0, 15), (-10, 0), (-5, 0), (5, 0), (10, 0)]
