# @package _global_
# python evaluate.py experiment=iris_synthetic ckpt_path=outputs/clgm_synthetic/runs/<stamp>/checkpoints/best.ckpt  — Tab. 5.1's metric on the embedded test subjects
# single eyes: the iris-centre error normalised by 2 eye widths (an inter-ocular-distance stand-in) <= 0.05 / 0.1 / 0.25
defaults:
  - /iris: iris_schema   # the iris section's schema and defaults: nodgaze.gaze.tasks.IrisConfig
  - override /data: synthetic
  - override /task: evaluate_iris
  - override /callbacks: none
task_name: iris_synthetic
tags: [iris, synthetic]
model: null
trainer: null
iris:
  mode: synthetic   # the error normalised by synthetic_norm_eye_widths eye widths (default 2)
