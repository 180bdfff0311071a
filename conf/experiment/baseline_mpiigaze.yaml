# @package _global_
# python train.py experiment=baseline_mpiigaze data.root=/path/to/MPIIGaze data.fold=0  — Baseline gaze regressor (thesis §5.7.3, Fig. 5.5b) on MPIIGaze
# all folds (15-fold leave-one-subject-out: -m data.fold="range(15)"), then the per-fold and mean ± std table: python -m nodgaze.core.aggregate outputs/baseline_mpiigaze/multiruns/<stamp>
defaults:
  - override /data: mpiigaze
  - override /model: baseline
task_name: baseline_mpiigaze
tags: [baseline, mpiigaze]
