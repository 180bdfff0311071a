# @package _global_
# python evaluate.py experiment=headfusion_igt  — IGT quality (thesis §3.6.4, Tab. 3.1) on the embedded synthetic sequences; with data=biwi data.root=... on BIWI
defaults:
  - override /task: igt
  - override /data: rgbd_synthetic
  - /headpose: default
task_name: headfusion_igt
tags: [headpose, igt]
