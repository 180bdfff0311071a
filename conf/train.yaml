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
ckpt_path: null   # a checkpoint to start from / test; "last" resumes this run folder's last.ckpt
# a multirun job whose folder already holds a complete metrics.json with the same overrides is skipped,
# so rerunning an interrupted sweep with the same hydra.sweep.dir finishes only what is missing
skip_finished: true
seed: 42
# the metric the checkpoint callback, early stopping and Hydra sweepers optimise
optimized_metric: val/angular_error_deg
