"""The multitask loss (thesis §5.6.2, eq. 5.6) on mixed batches (§5.6.4).

``L = w_l * ||l_p - l_g||_2 + w_g * ||g_p - g_g||_1``: the landmark term is the mean over the 17
landmarks of the Euclidean distance in pixels, on the samples with ``has_landmarks`` (synthetic ones in
mixed batches); the gaze term the L1 norm of the pitch/yaw difference in radians, on the samples with
``has_gaze`` (real ones). Nothing supervises the CLGM coefficients, the scale or the translation.
"""

from __future__ import annotations

import torch

__all__ = ["multitask_loss", "landmark_distances"]


def landmark_distances(pred: torch.Tensor, true: torch.Tensor) -> torch.Tensor:
    """``(B, L, 2)`` pixels -> ``(B, L)`` Euclidean distances."""
    return (pred - true).norm(dim=-1)


def multitask_loss(out: dict, batch: dict, w_l: float = 1.0, w_g: float = 1.0) -> tuple[torch.Tensor, dict]:
    """Eq. 5.6 for one batch; returns the loss and its parts (``landmark``, ``gaze``; NaN when absent).

    ``out``: the net's ``gaze (B, 2)`` and optionally ``landmarks (B, 17, 2)``; ``batch``: the
    datamodule's dict (``gaze``, ``landmarks``, ``has_gaze``, ``has_landmarks``).
    """
    gaze = out["gaze"]
    zero = gaze.sum() * 0.0  # keeps the graph when a term has no sample in this batch
    parts = {"gaze": torch.full((), float("nan")), "landmark": torch.full((), float("nan"))}
    loss = zero
    mg = batch["has_gaze"]
    if w_g and mg.any():
        lg = (gaze[mg] - batch["gaze"][mg]).abs().sum(dim=1).mean()
        loss = loss + w_g * lg
        parts["gaze"] = lg.detach()
    lm = out.get("landmarks")
    ml = batch["has_landmarks"]
    if lm is not None and w_l and ml.any():
        ll = landmark_distances(lm[ml], batch["landmarks"][ml]).mean()
        loss = loss + w_l * ll
        parts["landmark"] = ll.detach()
    return loss, parts
