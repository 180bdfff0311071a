# Eye crops made as the analysis (analyze.py) makes them (nodgaze.analysis.gazeset, docs/analysis.md): renderer
# persons of the synthetic domain (seeds >= 100) composited into a frame at a webcam / Kinect distance (eyes
# 12-30 px wide), sensor effects, cropped through the analysis's data normalisation with tracking errors;
# gaze labels only (no landmarks); rendered once into data/cache/analysis_eye_set/
defaults:
  - common/gaze@_here_
  - _self_
root: ${paths.cache_dir}/analysis_eye_set
source:
  _target_: nodgaze.analysis.eyesets.analysis_eye_sets
  _partial_: true
  seeds: [100, 148]     # two blocks of 48 persons (each block one cache entry)
  num_subjects: 48
  samples_per_subject: 160
  distance_mm: [400.0, 900.0]
  corner_noise_mm: 1.5
  rotation_noise_deg: 1.5
  context: face         # the eye composited into a rendered head of the person (face); flat = a skin patch (model 2026.12.3)
  shared_dir: ${paths.shared_dir}
  cache_dir: ${paths.cache_dir}
  workers: 1
val_subjects: 4
test_subjects: 8
batch_size: 128
