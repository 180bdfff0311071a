# @package _global_
# python evaluate.py experiment=landmark_gaze_correlation  — landmark/gaze correlation of thesis §5.3, Fig. 5.1(b, c), on our UnityEyes-style renderer (metrics.json: corr_iris_x_yaw, corr_iris_y_pitch, corr_lid_y_pitch_mean, corr_lid_x_yaw_mean, per landmark; fig5_1b.png, fig5_1c.png)
# quick: python evaluate.py experiment=landmark_gaze_correlation eyes.num_samples=2000
defaults:
  - override /task: landmark_gaze_correlation
task_name: landmark_gaze_correlation
tags: [eyes, synthetic, clgm]

eyes:
  num_samples: 50000          # thesis: 50,000 UnityEyes samples
  gaze_range_deg: [45.0, 45.0] # (max |pitch|, max |yaw|), uniform (thesis: [-45°, 45°] for both)
  align: eyeball              # global eye centre: eyeball (fixed image point) | lid_center (per-sample lid mean)
  seed: 0
  num_workers: null           # null = all cores
  render_images: false        # the correlation uses landmarks only; true also renders the 36x60 images
  cache: true                 # data/cache/synth_eyes, keyed by every generation parameter
  cache_dir: null             # null = ${paths.cache_dir}/synth_eyes
