"""Torch twins of :mod:`nodgaze.geometry` (same conventions, differentiable, any leading batch shape)."""

from __future__ import annotations

import torch

__all__ = ["pitchyaw_to_vector", "vector_to_pitchyaw", "angular_error_deg", "pitchyaw_angular_error_deg"]


def _check(x: torch.Tensor, last: int, name: str) -> None:
    if not isinstance(x, torch.Tensor) or x.ndim < 1 or x.shape[-1] != last:
        shape = tuple(x.shape) if isinstance(x, torch.Tensor) else type(x).__name__
        raise ValueError(f"{name} must be a tensor of shape (..., {last}), got {shape}")


def pitchyaw_to_vector(pitchyaw: torch.Tensor) -> torch.Tensor:
    """``(..., 2)`` pitch/yaw radians -> ``(..., 3)`` unit vectors (docs/conventions.md)."""
    _check(pitchyaw, 2, "pitchyaw")
    p, y = pitchyaw[..., 0], pitchyaw[..., 1]
    return torch.stack([-torch.cos(p) * torch.sin(y), -torch.sin(p), -torch.cos(p) * torch.cos(y)], dim=-1)


def vector_to_pitchyaw(vector: torch.Tensor, eps: float = 1e-9) -> torch.Tensor:
    """``(..., 3)`` vectors -> ``(..., 2)`` pitch/yaw radians (docs/conventions.md)."""
    _check(vector, 3, "vector")
    v = vector / vector.norm(dim=-1, keepdim=True).clamp_min(eps)
    pitch = torch.asin((-v[..., 1]).clamp(-1 + 1e-7, 1 - 1e-7))
    yaw = torch.atan2(-v[..., 0], -v[..., 2])
    return torch.stack([pitch, yaw], dim=-1)


def angular_error_deg(a: torch.Tensor, b: torch.Tensor, eps: float = 1e-9) -> torch.Tensor:
    """Angle in degrees between ``(..., 3)`` vectors; differentiable away from 0° and 180°."""
    _check(a, 3, "a")
    _check(b, 3, "b")
    a = a / a.norm(dim=-1, keepdim=True).clamp_min(eps)
    b = b / b.norm(dim=-1, keepdim=True).clamp_min(eps)
    cross = torch.linalg.cross(a, b, dim=-1).norm(dim=-1)
    return torch.rad2deg(torch.atan2(cross, (a * b).sum(-1)))


def pitchyaw_angular_error_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Angular error in degrees between two ``(..., 2)`` pitch/yaw tensors."""
    return angular_error_deg(pitchyaw_to_vector(a), pitchyaw_to_vector(b))
