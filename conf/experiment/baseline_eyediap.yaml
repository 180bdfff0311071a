# @package _global_
# python train.py experiment=baseline_eyediap data.root=/path/to/EYEDIAP data.fold=0  — Baseline gaze regressor (thesis §5.7.3, Fig. 5.5b) on EYEDIAP
# all folds (person-independent, data.target=CS|FT: -m data.fold="range(16)"), then the per-fold and mean ± std table: python -m nodgaze.core.aggregate outputs/baseline_eyediap/multiruns/<stamp>
defaults:
  - override /data: eyediap
  - override /model: baseline
task_name: baseline_eyediap
tags: [baseline, eyediap]
