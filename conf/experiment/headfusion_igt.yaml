# @package _global_
# python evaluate.py experiment=headfusion_igt  — IGT quality (thesis §3.6.4, Tab. 3.1) on the embedded synthetic sequences; with data=biwi data.root=... on BIWI
defaults:
  - /headpose: default
  - override /task: igt
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: rgbd_synthetic
task_name: headfusion_igt
tags: [headpose, igt]
