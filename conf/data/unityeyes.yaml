# python evaluate.py task=inspect_data data=unityeyes data.root=/path/to/UnityEyes
# python train.py data=unityeyes data.root=/path/to/UnityEyes   (synthetic pretraining, thesis §5.7.3)
# UnityEyes renders (imgs/N.jpg + N.json): random crop centres/sizes for training, fixed crops for
# validation/test (thesis §5.6.4); subjects = skin textures (20 people); data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/UnityEyes
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: unityeyes
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    jitter: [0.1, 0.1]   # random centre shift (eye widths) and size factor 1 +- 0.1
    crops_per_image: 1
    seed: 0
    color: false
    fallback_eye_width: 0.45
    max_images: null
test_source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: unityeyes
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader: ${data.source.reader}
  overrides:
    jitter: null
    crops_per_image: 1
val_from: test_source   # validate on fixed crops, like the test split
protocol: random
val_subjects: 2
test_subjects: 4
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
