# python evaluate.py task=inspect_data data=mpiigaze data.root=/path/to/MPIIGaze
# python train.py data=mpiigaze data.root=/path/to/MPIIGaze data.fold=0   (15-fold LOSO: -m data.fold="range(15)")
# MPIIGaze normalized eyes (thesis §6.6.1-6.6.2), evaluation subset, right eyes mirrored; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/MPIIGaze
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: mpiigaze
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    eyes: [left, right]
    use_eval_subset: true
    mirror_right: true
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
  gaze_range_deg: [25.0, 35.0]
  head_range_deg: [15.0, 25.0]
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
protocol: loso
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
