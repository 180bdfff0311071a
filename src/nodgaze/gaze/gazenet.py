"""GazeNet, the generic gaze estimator of few-shot adaptation (thesis §6.6.2; Zhang et al. 2017).

A VGG16-style feature extractor on the eye image, then two FC layers with the head pose concatenated
after the first (as in GazeNet), then the gaze (pitch, yaw) in radians. ``width`` multiplies the VGG16
channel counts (64, 128, 256, 512, 512): ``width=1`` is the thesis's network (for GPUs,
``model=gazenet_full``), the CPU default is ``width=0.125``. ``blocks`` are the convolutions per stage
(VGG16: 2, 2, 3, 3, 3); every stage ends with 2x2 max pooling (``ceil_mode``, so 36x60 -> 2x2).

:meth:`GazeNet.features` is the second-to-last layer (SVRAdap's input, thesis §6.6.3);
:meth:`GazeNet.image_features` the conv trunk (DiffNet's shared extractor). The Lightning system is
:class:`GazeNetModule` (the L1 gaze regression of :class:`~nodgaze.gaze.module.GazeRegressionModule`).
"""

from __future__ import annotations

import torch
from torch import nn

from nodgaze.gaze.module import GazeRegressionModule
from nodgaze.core.constraints import PROBABILITY, Interval

VGG16_CHANNELS = (64, 128, 256, 512, 512)
VGG16_BLOCKS = (2, 2, 3, 3, 3)


class VGGFeatures(nn.Module):
    """VGG16-style conv trunk (conv3x3-BN-ReLU, max pooling after each stage), flattened output."""

    def __init__(self, in_channels: int = 1, width: float = 0.125, blocks=VGG16_BLOCKS,
                 image_hw: tuple[int, int] = (36, 60)):
        super().__init__()
        if width <= 0:
            raise ValueError(f"width must be positive, got {width}")
        if len(blocks) != len(VGG16_CHANNELS) or any(int(b) < 1 for b in blocks):
            raise ValueError(f"blocks must be {len(VGG16_CHANNELS)} positive conv counts, got {list(blocks)}")
        layers: list[nn.Module] = []
        c_in = in_channels
        h, w = image_hw
        for c, nb in zip(VGG16_CHANNELS, blocks):
            c_out = max(4, int(round(c * width)))
            for _ in range(int(nb)):
                layers += [nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
                           nn.ReLU(inplace=True)]
                c_in = c_out
            layers.append(nn.MaxPool2d(2, ceil_mode=True))
            h, w = -(-h // 2), -(-w // 2)
        self.features = nn.Sequential(*layers)
        self.out_features = c_in * h * w

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.features(image).flatten(1)


class GazeNet(nn.Module):
    """VGG16 features -> FC(hidden) -> [concat head pose] -> FC(hidden) -> gaze (thesis §6.6.2).

    ``hidden`` defaults to 4096 * width (GazeNet's 4096 at ``width=1``).
    """

    _parameter_constraints = {"in_channels": Interval(1, 16), "image_hw": Interval(4, 4096), "width": Interval(0, 16, lo_open=True),
                              "blocks": Interval(1, 16), "hidden": Interval(1, 65_536), "dropout": PROBABILITY}

    def __init__(self, in_channels: int = 1, image_hw: tuple[int, int] = (36, 60), width: float = 0.125,
                 blocks=VGG16_BLOCKS, hidden: int | None = None, dropout: float = 0.2):
        super().__init__()
        self.trunk = VGGFeatures(in_channels, width, tuple(blocks), tuple(image_hw))
        hidden = int(hidden) if hidden else max(16, int(round(4096 * width)))
        self.fc1 = nn.Sequential(nn.Linear(self.trunk.out_features, hidden), nn.ReLU(inplace=True),
                                 nn.Dropout(dropout))
        self.fc2 = nn.Sequential(nn.Linear(hidden + 2, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout))
        self.out = nn.Linear(hidden, 2)
        self.hidden = hidden

    def image_features(self, image: torch.Tensor) -> torch.Tensor:
        return self.trunk(image)

    def features(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        """The second-to-last layer (``hidden`` values), the input of SVRAdap (thesis §6.6.3)."""
        return self.fc2(torch.cat([self.fc1(self.trunk(image)), head], dim=1))

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        return self.out(self.features(image, head))


class GazeNetModule(GazeRegressionModule):
    """Lightning system of the generic estimator: GazeNet trained with the L1 gaze loss (thesis §6.6.2).

    Cross-subject protocols come from the data config (``data.protocol``: ColumbiaGaze ``kfold`` 5,
    MPIIGaze ``loso`` 15, the embedded real-like subjects ``random``); see docs/adaptation.md.
    """

    def __init__(self, net: GazeNet, optimizer, scheduler=None, num_logged_images: int = 32):
        super().__init__(net=net, optimizer=optimizer, scheduler=scheduler, num_logged_images=num_logged_images)
