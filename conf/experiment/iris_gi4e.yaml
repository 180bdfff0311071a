# @package _global_
# python evaluate.py experiment=iris_gi4e data.root=/path/to/GI4E ckpt_path=outputs/clgm_utmultiview/runs/<stamp>/checkpoints/best.ckpt  — Tab. 5.1
# iris centres of GI4E faces: eye crops (eye centred between its corners, eye width half the crop, aspect 0.6), histogram
# equalised, frontal head assumed; maximum normalised error over both eyes (inter-ocular distance) <= 0.05 / 0.1 / 0.25
defaults:
  - override /data: gi4e
  - override /task: evaluate_iris
  - override /callbacks: none
task_name: iris_gi4e
tags: [iris, gi4e]
model: null
trainer: null
requires:
  name: GI4E
  layout: "<root>/images/001_01.png ... 103_12.png and <root>/labels/<file>.txt (lines 001_01.png + 12 coordinates)"
  command: python evaluate.py experiment=iris_gi4e data.root=/path/to/GI4E ckpt_path=<run>/checkpoints/best.ckpt
  instead: python evaluate.py experiment=iris_synthetic ckpt_path=<clgm_synthetic run>/checkpoints/best.ckpt
iris:
  mode: gi4e
