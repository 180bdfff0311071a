# @package _global_
# python evaluate.py experiment=landmark_gaze_correlation  — landmark/gaze correlation of thesis §5.3, Fig. 5.1(b, c), on our UnityEyes-style renderer (metrics.json: corr_iris_x_yaw, corr_iris_y_pitch, corr_lid_y_pitch_mean, corr_lid_x_yaw_mean, per landmark; fig5_1b.png, fig5_1c.png)
# quick: python evaluate.py experiment=landmark_gaze_correlation eyes.num_samples=2000
defaults:
  - /eyes: frontal
  - override /task: landmark_gaze_correlation
  - override /data: null
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
task_name: landmark_gaze_correlation
tags: [eyes, synthetic, clgm]
