# @package _global_
# python evaluate.py experiment=nod_apply nod.input=<file.pose.csv> [nod.model=<file.skops> | nod.train_root=<folder>]  — detect nods and shakes with the shipped model (default), a saved one, or one trained first; writes <run dir>/<name>.gestures.csv and <name>.detections.png
defaults:
  - /nod: default
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_apply
task_name: nod_apply
tags: [nod, apply]
