# @package _global_
# python evaluate.py experiment=nod_gaze nod.test_root=<session run>/nod_eval  — gaze as a nod feature (thesis §7.2): the detector trained with and without the gaze-stability features on the same generator persons (busy: look-downs, turns), both tested on the session's participants (their tracked poses, analysed gaze, true nods and look-down distractors), the shipped model beside them
defaults:
  - /nod: default
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_gaze
task_name: nod_gaze
tags: [nod, gaze]
nod:
  source: synthetic
  generator:
    setting: busy
