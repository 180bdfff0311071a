# The embedded real-like subjects (data=synthetic) with the auxiliary synthetic source of mixed batches
# (thesis §5.6.4): each training batch holds mix_m real-like + mix_m synthetic samples, gaze loss on the real-like
# ones, landmark loss on the synthetic ones; synthetic gaze / head ranges match the real-like set's (§5.7.2),
# random crop centres and sizes (§5.6.4).
defaults:
  - synthetic
  - _self_
mix: true
mix_m: null
real_feeds: [gaze]
synthetic_feeds: [landmarks]
refine: none
synthetic:
  _target_: nodgaze.synth.eyeimages.make_gaze_set
  _partial_: true
  domain: synthetic
  num_subjects: 1
  samples_per_subject: 4000
  height: 36
  width: 60
  gaze_range_deg: ${data.source.gaze_range_deg}
  head_range_deg: ${data.source.head_range_deg}
  crop_jitter: [0.05, 0.1]
  seed: 1
  cache_dir: ${paths.cache_dir}/synth_eyes
