# @package _global_
# python evaluate.py experiment=nod_test data.root=<folder of pose/gesture pairs> [nod.model=<file.skops>]  — test a model (default: the shipped one) without training on the folder: event_f1/precision/recall, frame_f1, shake_event_f1, online_event_f1, per_file.csv
# on the held-out test generator setting: python evaluate.py experiment=nod_test nod.source=synthetic nod.generator.setting=test_mix nod.generator.seed=1000 nod.generator.n_persons=8
defaults:
  - /nod: test
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_test
task_name: nod_test
tags: [nod, test]
