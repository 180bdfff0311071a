# @package _global_
# python evaluate.py experiment=iris_gi4e data.root=/path/to/GI4E ckpt_path=outputs/clgm_utmultiview/runs/<stamp>/checkpoints/best.ckpt  — Tab. 5.1
# iris centres of GI4E faces: eye crops placed by dlib's 68-point eye corners (data.source.reader.crop_from=dlib; =labels: the
# labelled corners), eye centred between its corners, eye width half the crop, aspect 0.6, histogram equalised, frontal head
# assumed; predictions mapped back to image pixels; maximum normalised error over both eyes (labelled inter-ocular distance)
# <= 0.05 / 0.1 / 0.25; images where dlib finds no face: dlib_miss_count (docs/gaze.md)
defaults:
  - /iris: iris_schema   # the iris section's schema and defaults: nodgaze.gaze.tasks.IrisConfig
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
data:
  source:
    reader:
      crop_from: dlib   # the thesis's protocol (§5.7.4); labels: crop from the labelled eye corners
iris:
  mode: gi4e
