# @package _global_
# python train.py experiment=crtclgm_synthetic  — CrtCLGM + MTL (thesis §5.6.3): CLGM corrected with per-subject linear maps of the real-like training subjects
defaults:
  - clgm_synthetic
task_name: crtclgm_synthetic
tags: [crtclgm, synthetic]
pretrain:
  correct: true
