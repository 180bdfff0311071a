# @package _global_
# python evaluate.py experiment=nod_crossgen  — cross-generator validation (each generator setting held out in turn, plus person-held-out folds); selects features, kernel and event decoder on the held-out settings and trains the selected model; the shipped model: add nod.export=src/nodgaze/nod/models/nod_default.skops
defaults:
  - /nod: crossgen
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_crossgen
task_name: nod_crossgen
tags: [nod, crossgen]
