# @package _global_
# python evaluate.py experiment=nod_detect data.root=<folder of <name>.pose.csv + <name>.gestures.csv pairs>  — nod/shake detection, leave-one-person-out on any annotated pose-CSV folder (thesis §4.6.1)
defaults:
  - /nod: default
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_loso
task_name: nod_detect
tags: [nod, folder]
