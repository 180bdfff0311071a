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
  - hparams_search: null
  - debug: null

task_name: evaluate
tags: [dev]
ckpt_path: null   # a checkpoint to start from / test; "last" resumes this run folder's last.ckpt
# a multirun job whose folder already holds a complete metrics.json with the same overrides is skipped,
# so rerunning an interrupted sweep with the same hydra.sweep.dir finishes only what is missing
skip_finished: true
seed: 42
# the metric Hydra's sweepers optimise (set by hparams_search=...; null: none)
optimized_metric: null
