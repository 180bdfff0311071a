# Base of the mixed-batch settings of a real dataset (not a data= choice).
# mixed batches (thesis §5.6.4): data.mix=true -> mix_m real + mix_m synthetic samples per training batch,
# gaze loss on the real ones, landmark loss on the synthetic ones; synthetic refinement (§5.7.2); random crops
# of the synthetic eyes (§5.6.4)
mix: false
mix_m: null   # null: batch_size // 2
real_feeds: [gaze]
synthetic_feeds: [landmarks]
refine: none   # none | histeq | blur
blur_sigma: 1.0
synthetic:   # the embedded renderer by default (the dataset config sets the ranges); UnityEyes renders: see docs/datasets.md
  _target_: nodgaze.synth.eyeimages.make_gaze_set
  _partial_: true
  domain: synthetic
  num_subjects: 1
  samples_per_subject: 4000
  height: 36
  width: 60
  crop_jitter: [0.05, 0.1]   # random crop centres (±5% of the eye width) and sizes (±10%), thesis §5.6.4
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
