# @package _global_
# python evaluate.py experiment=headfusion_ubipose  — HeadFusion on the harder UbiPose-like synthetic sequences (thesis §3.6.1, Tab. 3.3/3.6; docs/headpose.md)
# a seated speaker turning to a second person (profiles held ~2 s), fast turns, a ~1.8 s hand-over-face occlusion,
# talking throughout; one out-of-model SFM person and the BIWI scanned head; dlib (re)initialisation.
# KLT's effect on LR: python evaluate.py -m experiment=headfusion_ubipose headpose.variant=no_klt,headfusion seed=0,1,2
defaults:
  - /headpose: default
  - override /task: headfusion
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: rgbd_synthetic
data:
  scripts: [ubipose, ubipose@biwi01]
  frames: 300
headpose:
  seed: ${seed}  # the run's seed: KLT features, sample choices (the oracle's noise too)
task_name: headfusion_ubipose
tags: [headpose, synthetic, ubipose]
