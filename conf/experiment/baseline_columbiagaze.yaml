# @package _global_
# python train.py experiment=baseline_columbiagaze data.root=/path/to/ColumbiaGaze data.fold=0  — Baseline gaze regressor (thesis §5.7.3, Fig. 5.5b) on ColumbiaGaze
# all folds (5-fold by subject: -m data.fold=0,1,2,3,4), then the per-fold and mean ± std table: python -m nodgaze.core.aggregate outputs/baseline_columbiagaze/multiruns/<stamp>
defaults:
  - override /data: columbiagaze
  - override /model: baseline
task_name: baseline_columbiagaze
tags: [baseline, columbiagaze]
