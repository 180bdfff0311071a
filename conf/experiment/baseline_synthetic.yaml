# @package _global_
# python train.py experiment=baseline_synthetic — the default job, named: Baseline on the embedded real-like synthetic subjects
defaults:
  - override /data: synthetic
  - override /model: baseline
task_name: baseline_synthetic
tags: [baseline, synthetic]
