# The embedded synthetic default (no download): "real-like" eyes rendered from the real UnityEyes
# assets, with subjects (fixed appearance, person-specific kappa and label bias — emulations, SPEC §2),
# split by subject into train / val / test.
# python evaluate.py task=inspect_data data=synthetic hydra.run.dir=D
_target_: nodgaze.data.GazeDataModule
root: ${paths.cache_dir}/synth_eyes   # where the rendered set is cached (no download)
on_error: raise
source:
  _target_: nodgaze.synth.eyes.make_gaze_set
  _partial_: true
  domain: real_like
  num_subjects: 16
  samples_per_subject: 400
  height: 36
  width: 60
  gaze_range_deg: [30.0, 40.0]
  head_range_deg: [20.0, 30.0]
  seed: 0
  cache_dir: ${data.root}
val_subjects: 2
test_subjects: 4
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
