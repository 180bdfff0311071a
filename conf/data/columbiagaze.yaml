# python evaluate.py task=inspect_data data=columbiagaze data.root=/path/to/ColumbiaGaze
# python train.py data=columbiagaze data.root=/path/to/ColumbiaGaze data.fold=0   (5-fold by subject: -m data.fold=0,1,2,3,4)
# ColumbiaGaze (thesis §6.6.1-6.6.2): dlib eye crops, labels from the filenames (sign conventions:
# docs/datasets.md); data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/ColumbiaGaze
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: columbiagaze
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    eyes: [left, right]
    mirror_right: true
    yaw_sign: 1.0
    pitch_sign: 1.0
    predictor_path: null   # null: shape_predictor_68_face_landmarks.dat of face-recognition-models
    upsample: 1
# mixed batches (thesis §5.6.4): data.mix=true -> mix_m real + mix_m synthetic samples per training batch,
# gaze loss on the real ones, landmark loss on the synthetic ones; synthetic refinement (§5.7.2)
mix: false
mix_m: null   # null: batch_size // 2
real_feeds: [gaze]
synthetic_feeds: [landmarks]
refine: none   # none | histeq | blur
blur_sigma: 1.0
synthetic:   # the embedded renderer by default; UnityEyes renders: see docs/datasets.md
  _target_: nodgaze.synth.eyes.make_gaze_set
  _partial_: true
  domain: synthetic
  num_subjects: 1
  samples_per_subject: 4000
  height: 36
  width: 60
  gaze_range_deg: [15.0, 45.0]
  head_range_deg: [5.0, 30.0]
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
protocol: kfold
num_folds: 5
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
