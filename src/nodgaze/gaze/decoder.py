"""The CLGM geometric decoder, differentiable (thesis §5.6.1, eq. 5.4-5.5).

Given the CLGM coefficients ``alpha``, the scale ``s``, the translation ``t`` and the head pose ``h``::

    landmarks = s * Pr * R(h) * [x(alpha), y(alpha), z] + t            (eq. 5.4)
    gaze      = R(h) * gaze_vector(pitch(alpha), yaw(alpha))            (eq. 5.5)

``x, y`` are the aligned landmark coordinates of the CLGM shape (eq. 5.3, mm, eyeball centre at the
origin, camera axes of a frontal view), ``z`` the artefact's per-landmark depth; ``Pr`` is the
orthographic projection onto the image plane (weak perspective: ``s`` absorbs focal / distance and the
crop's zoom); ``R(h) = R_cam_head(h) @ R_frontal^T`` rotates the frontal eye into the camera of the
crop (head pose convention of docs/ARCHITECTURE.md: ``R_cam_head = diag(1,-1,-1) Ry(-yaw) Rx(-pitch)``;
gaze vectors as :func:`nodgaze.geometry.torch.pitchyaw_to_vector`). Gaze depends on ``alpha`` and ``h``
only, never on ``s`` or ``t``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from nodgaze.geometry.torch import pitchyaw_to_vector, vector_to_pitchyaw
from nodgaze.gaze.clgm import CLGM, NL

__all__ = ["GeometricDecoder", "head_rotation"]


def head_rotation(head: torch.Tensor) -> torch.Tensor:
    """``(B, 2)`` head pitch/yaw -> ``(B, 3, 3)`` ``R(h)``: frontal-view camera axes -> the crop camera's.

    ``R(h) = F Ry(-yaw) Rx(-pitch) F`` with ``F = diag(1, -1, -1)`` (its own inverse).
    """
    p, y = head[..., 0], head[..., 1]
    cp, sp, cy, sy = torch.cos(p), torch.sin(p), torch.cos(y), torch.sin(y)
    o, z = torch.ones_like(p), torch.zeros_like(p)
    ry = torch.stack([cy, z, -sy, z, o, z, sy, z, cy], -1).reshape(head.shape[:-1] + (3, 3))   # Ry(-yaw)
    rx = torch.stack([o, z, z, z, cp, sp, z, -sp, cp], -1).reshape(head.shape[:-1] + (3, 3))   # Rx(-pitch)
    f = torch.diag(torch.tensor([1.0, -1.0, -1.0], dtype=head.dtype, device=head.device))
    return f @ ry @ rx @ f


class GeometricDecoder(nn.Module):
    """Eq. 5.4-5.5 over a :class:`~nodgaze.gaze.clgm.CLGM` held as buffers (saved with the weights)."""

    def __init__(self, clgm: CLGM | None = None, n_components: int | None = None):
        super().__init__()
        k = clgm.n_components if clgm is not None else int(n_components)
        for name in ("mean", "bases", "std", "depth", "translation0"):
            self.register_buffer(name, torch.zeros({"mean": (2 * NL + 2,), "bases": (k, 2 * NL + 2), "std": (k,),
                                                    "depth": (NL,), "translation0": (2,)}[name]))
        self.register_buffer("scale0", torch.ones(()))
        self.header: dict | None = None  # the artefact's config / version / key / meta (checkpoints carry it)
        if clgm is not None:
            self.set_clgm(clgm)

    @property
    def n_components(self) -> int:
        return int(self.std.shape[0])

    def set_clgm(self, clgm: CLGM) -> None:
        """Load a (possibly corrected) CLGM into the buffers; same number of components."""
        if clgm.n_components != self.n_components:
            raise ValueError(f"CLGM with {clgm.n_components} components for a decoder of {self.n_components}")
        f = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
        self.mean.copy_(f(clgm.mean))
        self.bases.copy_(f(clgm.bases))
        self.std.copy_(f(np.sqrt(clgm.eigenvalues)))
        self.depth.copy_(f(clgm.depth))
        self.scale0.copy_(f(clgm.scale0))
        self.translation0.copy_(f(clgm.translation0))
        self.header = clgm.header()

    def shape(self, alpha: torch.Tensor) -> torch.Tensor:
        """Eq. 5.3: ``(B, K)`` -> ``(B, 36)`` = [y_1..y_17, x_1..x_17, pitch, yaw]."""
        return self.mean + (alpha * self.std) @ self.bases

    def forward(self, alpha: torch.Tensor, scale: torch.Tensor, translation: torch.Tensor,
                head: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``alpha (B, K)``, ``scale (B,)`` px/mm, ``translation (B, 2)`` px, ``head (B, 2)`` rad ->
        ``landmarks (B, 17, 2)`` px (x, y) in the crop and ``gaze (B, 2)`` pitch/yaw rad (camera)."""
        v = self.shape(alpha)
        y, x, g = v[:, :NL], v[:, NL:2 * NL], v[:, 2 * NL:]
        pts = torch.stack([x, y, self.depth.expand_as(x)], dim=-1)            # (B, 17, 3) frontal view
        R = head_rotation(head)
        rotated = pts @ R.transpose(-1, -2)                                     # R(h) p
        landmarks = scale[:, None, None] * rotated[..., :2] + translation[:, None, :]   # s Pr R p + t
        gaze = vector_to_pitchyaw((R @ pitchyaw_to_vector(g)[..., None])[..., 0])
        return landmarks, gaze
