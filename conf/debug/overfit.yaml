# @package _global_
# python train.py debug=overfit — overfit 3 batches: train/loss must go to ~0
defaults:
  - default
trainer:
  max_epochs: 40
  overfit_batches: 3
