# python evaluate.py task=inspect_data data=utmultiview data.root=/path/to/UTMultiview
# python train.py data=utmultiview data.root=/path/to/UTMultiview data.fold=0   (3-fold by subject: -m data.fold=0,1,2)
# UTMultiview (thesis §5.7.1, Sugano et al. 2014): train on the synthesised views of the training subjects,
# test on the real 'test' images of the held-out third; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/UTMultiview
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: utmultiview
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    folders: [synth]
    eyes: [left, right]
    mirror_right: true
test_source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: utmultiview
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader: ${data.source.reader}
  overrides:
    folders: [test]
# mixed batches (thesis §5.6.4): data.mix=true -> mix_m real + mix_m synthetic samples per training batch,
# gaze loss on the real ones, landmark loss on the synthetic ones; synthetic refinement (§5.7.2)
mix: false
mix_m: null   # null: batch_size // 2
real_feeds: [gaze]
synthetic_feeds: [landmarks]
refine: histeq   # none | histeq | blur
blur_sigma: 1.0
synthetic:   # the embedded renderer by default; UnityEyes renders: see docs/datasets.md
  _target_: nodgaze.synth.eyes.make_gaze_set
  _partial_: true
  domain: synthetic
  num_subjects: 1
  samples_per_subject: 4000
  height: 36
  width: 60
  gaze_range_deg: [55.0, 70.0]
  head_range_deg: [30.0, 40.0]
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
protocol: kfold
num_folds: 3
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
