# @package _global_
# python train.py experiment=mpiigaze_synthetic  — MPIIGaze net (Zhang et al. 2015) contrast (thesis §5.7.3) on the embedded real-like subjects
defaults:
  - clgm_synthetic
  - override /model: mpiigaze
task_name: mpiigaze_synthetic
tags: [mpiigaze, synthetic]
