# python evaluate.py task=inspect_data data=eyediap data.root=/path/to/EYEDIAP
# python train.py data=eyediap data.root=/path/to/EYEDIAP data.fold=0                 (CS: train SP-CS, test SP-CS + MP-CS)
# python train.py -m data=eyediap data.target=FT data.fold="range(16)"                   (FT: train SP-FT, test SP-FT + MP-FT)
# Eyediap person-independent protocol (thesis §5.7.1): leave one person out, cross-session test; eyes
# rectified to a frontal virtual camera; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/EYEDIAP
on_error: raise
target: CS
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: eyediap
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    sessions: ["SP-${data.target}"]
    conditions: null
    eyes: [left, right]
    frame_step: 15
    mirror_right: true
    focal_norm: 960.0
    distance_norm: 600.0
    head_axes: [1.0, 1.0, 1.0]
    extrinsics: camera_to_world   # X_cam = R^T (X_world - T); checked by eye_reprojection_px_median
test_source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: eyediap
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader: ${data.source.reader}
  overrides:
    sessions: ["SP-${data.target}", "MP-${data.target}"]
# mixed batches (thesis §5.6.4): data.mix=true -> mix_m real + mix_m synthetic samples per training batch,
# gaze loss on the real ones, landmark loss on the synthetic ones; synthetic refinement (§5.7.2)
mix: false
mix_m: null   # null: batch_size // 2
real_feeds: [gaze]
synthetic_feeds: [landmarks]
refine: blur   # none | histeq | blur
blur_sigma: 1.0
synthetic:   # the embedded renderer by default; UnityEyes renders: see docs/datasets.md
  _target_: nodgaze.synth.eyes.make_gaze_set
  _partial_: true
  domain: synthetic
  num_subjects: 1
  samples_per_subject: 4000
  height: 36
  width: 60
  gaze_range_deg: [35.0, 40.0]
  head_range_deg: [20.0, 30.0]
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
protocol: loso
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
