# @package _global_
# python train.py experiment=baseline_synthetic — Baseline (thesis §5.7.3, Fig. 5.5b) on the embedded real-like subjects, the contrast of clgm_synthetic
# pretrained on synthetic eyes and trained on the same mixed batches as the CLGM (its gaze loss sees only the real-like samples)
defaults:
  - clgm_synthetic
  - override /model: baseline
task_name: baseline_synthetic
tags: [baseline, synthetic]
