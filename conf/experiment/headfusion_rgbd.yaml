# @package _global_
# python evaluate.py experiment=headfusion_rgbd data.root=PATH  — HeadFusion on a generic RGB-D folder (layout: nodgaze.headpose.io.rgbd_folder, docs/headpose.md)
# metrics against ground truth only where the folder has a *.pose.csv; poses, mesh and overlay video always
defaults:
  - /headpose: default
  - override /task: headfusion
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: rgbd_folder
headpose:
  seed: ${seed}  # the run's seed: KLT features, sample choices (the oracle's noise too)
task_name: headfusion_rgbd
tags: [headpose, rgbd]
