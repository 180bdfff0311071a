"""Gaze redirection (thesis §6.4): the redirection net, its bilinear sampler, synthetic pre-training
and self-supervised domain adaptation. See docs/adaptation.md."""

from nodgaze.redirection.angles import DeltaGazeRange, dg_range
from nodgaze.redirection.net import RedirectionNet
from nodgaze.redirection.sampler import identity_field, warp

__all__ = ["DeltaGazeRange", "RedirectionNet", "dg_range", "identity_field", "warp"]
