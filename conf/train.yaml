# python train.py [experiment=NAME] [overrides...]  — fit, then test the best checkpoint (Lightning).
# With no arguments: experiment=clgm_synthetic (CLGM + MTL on the embedded real-like subjects, thesis ch. 5).
defaults:
  - _self_
  - data: synthetic
  - model: baseline
  - callbacks: default
  - logger: tensorboard
  - trainer: default
  - paths: default
  - hydra: default
  - task: gaze_fit_test
  - clgm: default
  - pretrain: null
  - experiment: clgm_synthetic
  - hparams_search: null
  - debug: null

task_name: train
tags: [dev]
train: true
test: true
ckpt_path: null
seed: 42
# the metric the checkpoint callback, early stopping and Hydra sweepers optimise
optimized_metric: val/angular_error_deg
