# @package _global_
# python evaluate.py experiment=nod_cross nod.train_root=<folder A> nod.test_root=<folder B>  — cross-dataset: train on one folder of pose/gesture pairs, test on another (thesis §4.6.2, Tab. 4.3)
defaults:
  - /nod: default
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_cross
task_name: nod_cross
tags: [nod, cross]
