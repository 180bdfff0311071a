# python evaluate.py experiment=NAME | task=NAME [overrides...]  — evaluation and analysis targets.
defaults:
  - _self_
  - data: synthetic
  - model: baseline
  - callbacks: none
  - logger: tensorboard
  - trainer: default
  - paths: default
  - hydra: default
  - task: test_checkpoint
  - experiment: null
  - debug: null

task_name: evaluate
tags: [dev]
ckpt_path: null
seed: 42
