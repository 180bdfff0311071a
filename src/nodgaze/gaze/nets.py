"""Gaze networks (plain ``nn.Module``s; the Lightning systems live in :mod:`nodgaze.gaze.module`)."""

from __future__ import annotations

import torch
from torch import nn


class EyeEncoder(nn.Module):
    """The shared trunk of the thesis's gaze networks: 4 conv layers on a 36x60 eye image (thesis §5.6.4, App. A1).

    conv3x3-BN-ReLU x4 with 2x2 max pooling after the 2nd and 4th layers; output flattened.
    """

    def __init__(self, in_channels: int = 1, channels: tuple[int, int, int, int] = (32, 32, 64, 64),
                 image_hw: tuple[int, int] = (36, 60)):
        super().__init__()
        layers: list[nn.Module] = []
        c_in = in_channels
        for i, c in enumerate(channels):
            layers += [nn.Conv2d(c_in, c, 3, padding=1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]
            if i in (1, 3):
                layers.append(nn.MaxPool2d(2))
            c_in = c
        self.features = nn.Sequential(*layers)
        h, w = image_hw
        self.out_features = channels[-1] * (h // 4) * (w // 4)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.features(image).flatten(1)


class BaselineGazeNet(nn.Module):
    """Baseline: direct gaze regression from the eye image with the head pose (thesis §5.7.3, Fig. 5.5b).

    The head pose (pitch, yaw) is concatenated with the conv features before the first FC layer;
    two FC layers output gaze pitch/yaw in radians.
    """

    def __init__(self, in_channels: int = 1, image_hw: tuple[int, int] = (36, 60), hidden: int = 256,
                 channels: tuple[int, int, int, int] = (32, 32, 64, 64), dropout: float = 0.2):
        super().__init__()
        self.encoder = EyeEncoder(in_channels, tuple(channels), tuple(image_hw))
        self.head_fc = nn.Sequential(
            nn.Linear(self.encoder.out_features + 2, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout),
            nn.Linear(hidden, 2),
        )

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        return self.head_fc(torch.cat([self.encoder(image), head], dim=1))
