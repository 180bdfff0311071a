# @package _global_
# python train.py debug=limit — a few batches per epoch for a few epochs
defaults:
  - default
trainer:
  max_epochs: 3
  limit_train_batches: 0.05
  limit_val_batches: 0.1
  limit_test_batches: 0.1
