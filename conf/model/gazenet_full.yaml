# GazeNet at the thesis's size (VGG16 widths, 4096-unit FC layers; thesis §6.6.2) — for GPUs (trainer=gpu)
defaults:
  - gazenet
  - _self_
net:
  width: 1.0
