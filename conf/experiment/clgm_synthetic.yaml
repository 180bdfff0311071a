# @package _global_
# python train.py experiment=clgm_synthetic  — the default job: CLGM + MTL (thesis §5.6, Fig. 5.2) on the embedded real-like subjects
# pretrained on synthetic eyes, then mixed batches (landmark loss on synthetic, gaze loss on real-like); contrasts:
# crtclgm_synthetic, mtl_synthetic, baseline_synthetic, mpiigaze_synthetic (docs/gaze.md)
defaults:
  - override /data: synthetic_mtl
  - override /model: clgm
  - override /pretrain: synthetic
task_name: clgm_synthetic
tags: [clgm, synthetic]
trainer:
  max_epochs: 2
pretrain:
  epochs: 1
