# @package _global_
# python evaluate.py experiment=headfusion_biwi data.root=../shared/fixtures/biwi/hpdb  — HeadFusion on BIWI (thesis §3.6.1, Tab. 3.2; rotation-only evaluation)
# the real fixture frame: dlib finds the face, the pose is initialised from the landmarks and refined by ICP
defaults:
  - /headpose: default
  - override /task: headfusion
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: biwi
headpose:
  seed: ${seed}  # the run's seed: KLT features, sample choices (the oracle's noise too)
task_name: headfusion_biwi
tags: [headpose, biwi]
