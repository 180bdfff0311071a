"""GazeNet: the VGG16 layout at width 1, the width multiplier, and that it learns."""

import torch
from torch import nn

from nodgaze.gaze.gazenet import GazeNet, VGGFeatures

VGG16_CONV_WEIGHTS = 14_710_464  # VGG16's 13 conv kernels on RGB input (weights, no biases)


def test_width_one_is_the_vgg16_trunk():
    trunk = VGGFeatures(in_channels=3, width=1.0, image_hw=(36, 60))
    convs = [m for m in trunk.modules() if isinstance(m, nn.Conv2d)]
    assert len(convs) == 13
    assert sum(m.weight.numel() for m in convs) == VGG16_CONV_WEIGHTS
    assert trunk.out_features == 512 * 2 * 2  # 36x60 after five ceil-mode poolings


def test_width_multiplier_and_features():
    small, full = GazeNet(width=0.125), GazeNet(width=1.0)
    assert small.hidden == 512 and full.hidden == 4096
    n_small = sum(p.numel() for p in small.parameters())
    n_full = sum(p.numel() for p in full.parameters())
    assert 40 < n_full / n_small < 80
    x, h = torch.rand(3, 1, 36, 60), torch.zeros(3, 2)
    assert small(x, h).shape == (3, 2) and small.features(x, h).shape == (3, 512)


def test_gazenet_learns_a_spot_position():
    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(0)
    n = 128
    gaze = torch.rand(n, 2, generator=g) - 0.5
    img = torch.zeros(n, 1, 36, 60)
    for i, (p, y) in enumerate(gaze):
        r, c = int(18 + p * 24), int(30 + y * 40)
        img[i, 0, r - 2:r + 3, c - 2:c + 3] = 1.0
    net = GazeNet(width=0.0625, hidden=32, dropout=0.0)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses = []
    for _ in range(40):
        opt.zero_grad()
        loss = (net(img, torch.zeros(n, 2)) - gaze).abs().sum(1).mean()
        loss.backward()
        opt.step()
        losses.append(float(loss))
    assert losses[-1] < 0.5 * losses[0]
