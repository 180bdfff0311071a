# @package _global_
# python train.py experiment=baseline_utmultiview data.root=/path/to/UTMultiview data.fold=0  — Baseline gaze regressor (thesis §5.7.3, Fig. 5.5b) on UTMultiview
# as every model of §5.7.3: pretrained on the synthetic eyes, then the same mixed batches with random crops as clgm_utmultiview (its gaze loss sees only the real samples)
# all folds (3-fold by subject: -m data.fold=0,1,2), then the per-fold and mean ± std table: python -m nodgaze.core.aggregate outputs/baseline_utmultiview/multiruns/<stamp>
defaults:
  - clgm_utmultiview
  - override /model: baseline
task_name: baseline_utmultiview
tags: [baseline, utmultiview]
