# The embedded synthetic RGB-D head sequences (nodgaze.synth.rgbd; SFM identity + expression, skull and
# hair, torso, hand occlusions, speech, Kinect-like depth), generated once and cached under root.
# Schema and defaults: nodgaze.headpose.io.sequences.SyntheticSequences (the generator's fields: seed,
# scripts, frames, width, height, distance_mm, noise_scale, hole_scale, shape_std, ...; sequences, max_frames).
defaults:
  - rgbd_synthetic_schema
  - _self_
root: ${paths.cache_dir}
