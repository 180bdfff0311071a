# python evaluate.py task=inspect_data data=gi4e data.root=/path/to/GI4E
# GI4E iris centres (thesis §5.7.4, Tab. 5.1): evaluation only — no gaze labels (has_gaze false), iris
# centre at landmark 16; every subject is in the test split; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/GI4E
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: gi4e
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
  reader:
    eyes: [left, right]
    mirror_right: true
    labels_file: null   # null: any .txt under root whose lines are "xxx_yy.png" + 12 coordinates
    equalize: true
protocol: test_only
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
