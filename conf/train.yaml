# python train.py [experiment=NAME] [overrides...]  — fit, then test the best checkpoint (Lightning).
defaults:
  - _self_
  - data: synthetic
  - model: baseline
  - callbacks: default
  - logger: tensorboard
  - trainer: default
  - paths: default
  - hydra: default
  - task: fit_test
  - experiment: null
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
