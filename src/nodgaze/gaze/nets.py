"""Gaze networks (plain ``nn.Module``s; the Lightning systems live in :mod:`nodgaze.gaze.module`)."""

from __future__ import annotations

import torch
from torch import nn
from nodgaze.core.constraints import PROBABILITY, Interval
from nodgaze.gaze.decoder import GeometricDecoder


class EyeEncoder(nn.Module):
    """The shared trunk of the thesis's gaze networks: 4 conv layers on a 36x60 eye image (thesis §5.6.4, App. A1).

    conv3x3-BN-ReLU x4 with 2x2 max pooling after the layers ``pool_after`` (0-based; default after the 2nd
    and 4th); output flattened. The configs' CPU size pools after the 1st and 3rd (4x fewer operations).
    """

    def __init__(self, in_channels: int = 1, channels: tuple[int, int, int, int] = (32, 32, 64, 64),
                 image_hw: tuple[int, int] = (36, 60), pool_after: tuple[int, ...] = (1, 3)):
        super().__init__()
        layers: list[nn.Module] = []
        c_in = in_channels
        for i, c in enumerate(channels):
            layers += [nn.Conv2d(c_in, c, 3, padding=1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]
            if i in tuple(pool_after):
                layers.append(nn.MaxPool2d(2))
            c_in = c
        self.features = nn.Sequential(*layers)
        h, w = image_hw
        for _ in pool_after:
            h, w = h // 2, w // 2
        self.out_features = channels[-1] * h * w

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.features(image).flatten(1)


class BaselineGazeNet(nn.Module):
    """Baseline: direct gaze regression from the eye image with the head pose (thesis §5.7.3, Fig. 5.5b).

    The head pose (pitch, yaw) is concatenated with the conv features before the first FC layer;
    two FC layers output gaze pitch/yaw in radians.
    """

    _parameter_constraints = {"in_channels": Interval(1, 16), "image_hw": Interval(4, 4096), "hidden": Interval(1, 65_536),
                              "channels": Interval(1, 4096), "dropout": PROBABILITY, "pool_after": Interval(0, 3)}

    kind = "baseline"

    def __init__(self, in_channels: int = 1, image_hw: tuple[int, int] = (36, 60), hidden: int = 256,
                 channels: tuple[int, int, int, int] = (32, 32, 64, 64), dropout: float = 0.2,
                 pool_after: tuple[int, ...] = (1, 3)):
        super().__init__()
        self.config = dict(in_channels=in_channels, image_hw=list(image_hw), hidden=hidden, channels=list(channels),
                           dropout=dropout, pool_after=list(pool_after))
        self.encoder = EyeEncoder(in_channels, tuple(channels), tuple(image_hw), tuple(pool_after))
        self.head_fc = nn.Sequential(
            nn.Linear(self.encoder.out_features + 2, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout),
            nn.Linear(hidden, 2),
        )

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        return self.head_fc(torch.cat([self.encoder(image), head], dim=1))


def _branch(n_in: int, hidden: int, n_out: int, dropout: float = 0.0, zero_last: bool = False) -> nn.Sequential:
    """Two fully connected layers (the task branches of thesis §5.6.4 / App. A1)."""
    last = nn.Linear(hidden, n_out)
    if zero_last:  # start at the branch's reference output (CLGM mean shape, s0, t0)
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)
    return nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout), last)


class CLGMNet(nn.Module):
    """The CLGM multitask network (thesis §5.6.4, App. A1, Fig. 5.2): encoder + geometric decoder.

    4 shared conv layers (:class:`EyeEncoder`), then three branches of 2 FC layers: CLGM coefficients
    alpha (head pose concatenated before its first FC layer), scale ``s = s0 * exp(.)`` and translation
    ``t = t0 + (W, H) * (.)``; the :class:`~nodgaze.gaze.decoder.GeometricDecoder` turns them into 17
    landmarks and the gaze (eq. 5.4-5.5). ``forward`` returns a dict with ``gaze``, ``landmarks``,
    ``alpha``, ``scale``, ``translation``.
    """

    _parameter_constraints = {**BaselineGazeNet._parameter_constraints, "geo_hidden": Interval(1, 65_536),
                              "n_components": Interval(1, 36)}

    kind = "clgm"

    def __init__(self, clgm=None, n_components: int | None = None, in_channels: int = 1,
                 image_hw: tuple[int, int] = (36, 60), hidden: int = 256, geo_hidden: int = 64,
                 channels: tuple[int, int, int, int] = (32, 32, 64, 64), dropout: float = 0.2,
                 pool_after: tuple[int, ...] = (1, 3)):
        super().__init__()

        self.clgm = clgm  # the artefact (with its build matrix, for the correction); not a module
        self.decoder = GeometricDecoder(clgm, n_components)
        k = self.decoder.n_components
        self.config = dict(n_components=k, in_channels=in_channels, image_hw=list(image_hw), hidden=hidden,
                           geo_hidden=geo_hidden, channels=list(channels), dropout=dropout,
                           pool_after=list(pool_after))
        self.encoder = EyeEncoder(in_channels, tuple(channels), tuple(image_hw), tuple(pool_after))
        f = self.encoder.out_features
        self.alpha_branch = _branch(f + 2, hidden, k, dropout, zero_last=True)
        self.scale_branch = _branch(f, geo_hidden, 1, zero_last=True)
        self.translation_branch = _branch(f, geo_hidden, 2, zero_last=True)
        self.register_buffer("hw_scale", torch.tensor([float(image_hw[1]), float(image_hw[0])]))

    def set_clgm(self, clgm) -> None:
        """Give the decoder another CLGM of the same size (the corrected one, thesis §5.6.3)."""
        self.clgm = clgm
        self.decoder.set_clgm(clgm)

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> dict:
        feat = self.encoder(image)
        alpha = self.alpha_branch(torch.cat([feat, head], dim=1))
        scale = self.decoder.scale0 * torch.exp(self.scale_branch(feat)[:, 0])
        translation = self.decoder.translation0 + self.hw_scale * self.translation_branch(feat)
        landmarks, gaze = self.decoder(alpha, scale, translation, head)
        return {"gaze": gaze, "landmarks": landmarks, "alpha": alpha, "scale": scale, "translation": translation}


class MTLNet(nn.Module):
    """MTL contrast (thesis §5.7.3, Fig. 5.5a): shared encoder, two direct branches of 2 FC layers for the
    17 landmarks (px, offsets from the crop centre) and the gaze, head pose concatenated in both."""

    _parameter_constraints = BaselineGazeNet._parameter_constraints

    kind = "mtl"

    def __init__(self, in_channels: int = 1, image_hw: tuple[int, int] = (36, 60), hidden: int = 256,
                 channels: tuple[int, int, int, int] = (32, 32, 64, 64), dropout: float = 0.2,
                 num_landmarks: int = 17, pool_after: tuple[int, ...] = (1, 3)):
        super().__init__()
        self.config = dict(in_channels=in_channels, image_hw=list(image_hw), hidden=hidden, channels=list(channels),
                           dropout=dropout, num_landmarks=num_landmarks, pool_after=list(pool_after))
        self.encoder = EyeEncoder(in_channels, tuple(channels), tuple(image_hw), tuple(pool_after))
        f = self.encoder.out_features
        self.num_landmarks = num_landmarks
        self.landmark_branch = _branch(f + 2, hidden, 2 * num_landmarks, dropout)
        self.gaze_branch = _branch(f + 2, hidden, 2, dropout)
        self.register_buffer("centre", torch.tensor([image_hw[1] / 2.0, image_hw[0] / 2.0]))

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> dict:
        x = torch.cat([self.encoder(image), head], dim=1)
        lm = self.landmark_branch(x).view(-1, self.num_landmarks, 2) + self.centre
        return {"gaze": self.gaze_branch(x), "landmarks": lm}


class MPIIGazeNet(nn.Module):
    """The MPIIGaze network of Zhang et al. (CVPR 2015), contrast of thesis §5.7.3: LeNet-style
    conv(20, 5x5) - maxpool - conv(50, 5x5) - maxpool - FC 500 + ReLU, head pose concatenated to the
    FC output, linear gaze regression."""

    _parameter_constraints = {"in_channels": Interval(1, 16), "image_hw": Interval(4, 4096), "hidden": Interval(1, 65_536)}

    kind = "mpiigaze"

    def __init__(self, in_channels: int = 1, image_hw: tuple[int, int] = (36, 60), hidden: int = 500):
        super().__init__()
        self.config = dict(in_channels=in_channels, image_hw=list(image_hw), hidden=hidden)
        self.features = nn.Sequential(nn.Conv2d(in_channels, 20, 5), nn.MaxPool2d(2), nn.Conv2d(20, 50, 5),
                                      nn.MaxPool2d(2))
        h, w = image_hw
        n = 50 * (((h - 4) // 2 - 4) // 2) * (((w - 4) // 2 - 4) // 2)
        self.fc = nn.Sequential(nn.Linear(n, hidden), nn.ReLU(inplace=True))
        self.out = nn.Linear(hidden + 2, 2)

    def forward(self, image: torch.Tensor, head: torch.Tensor) -> torch.Tensor:
        return self.out(torch.cat([self.fc(self.features(image).flatten(1)), head], dim=1))


NETS = {c.kind: c for c in (BaselineGazeNet, CLGMNet, MTLNet, MPIIGazeNet)}
