# @package _global_
# python train.py experiment=baseline_eyediap data.root=/path/to/EYEDIAP data.fold=0  — Baseline gaze regressor (thesis §5.7.3, Fig. 5.5b) on EYEDIAP
# as every model of §5.7.3: pretrained on the synthetic eyes, then the same mixed batches with random crops as clgm_eyediap_cs (data.target=FT for the FT sessions)
# all folds (person-independent: -m data.fold="range(16)"), then the per-fold and mean ± std table: python -m nodgaze.core.aggregate outputs/baseline_eyediap/multiruns/<stamp>
# test errors per session type: test/angular_error_deg_SP and _MP (Fig. 5.6b's columns)
defaults:
  - clgm_eyediap_cs
  - override /model: baseline
task_name: baseline_eyediap
tags: [baseline, eyediap]
