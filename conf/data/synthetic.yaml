# The embedded synthetic default (no download): "real-like" eyes rendered from the real UnityEyes
# assets, with subjects (fixed appearance; person effects — emulations we inject, docs/eyes.md: physical =
# kappa as an eyeball-frame rotation with adult statistics, lid aperture, labels from a 3D eye centre and
# target that are a few mm off; linear = the earlier `label = a * true + b`), split by subject into train / val / test.
# python evaluate.py task=inspect_data data=synthetic hydra.run.dir=D
defaults:
  - common/gaze@_here_
  - _self_
root: ${paths.cache_dir}/synth_eyes   # where the rendered set is cached (no download)
source:
  _target_: nodgaze.synth.eyeimages.make_gaze_set
  _partial_: true
  domain: real_like
  person_effects: physical   # physical | linear (docs/eyes.md, "Person effects")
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
