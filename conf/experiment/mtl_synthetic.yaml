# @package _global_
# python train.py experiment=mtl_synthetic  — MTL contrast (thesis §5.7.3, Fig. 5.5a) on the embedded real-like subjects
defaults:
  - clgm_synthetic
  - override /model: mtl
task_name: mtl_synthetic
tags: [mtl, synthetic]
