# @package _global_
# python train.py debug=fdr — one batch of train, val and test (Lightning fast_dev_run)
defaults:
  - default
trainer:
  fast_dev_run: true
