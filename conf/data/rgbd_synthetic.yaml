# The embedded synthetic RGB-D head sequences (nodgaze.synth.rgbd; identity + expression, skull and
# hair, torso, hand occlusions, speech, Kinect-like depth), generated once and cached under root.
# Default identities are OUT of the SFM model (data.identity=out_of_model: SFM sample + a smooth displacement
# outside the SFM span of deform_mm RMS, asymmetric, a bumped skull with a hair layer) and one script runs
# with the BIWI scanned head (speech@biwi01; ../shared/fixtures/biwi/hpdb/01.obj, non-commercial research use);
# data.identity=in_model gives the old exact-SFM faces (docs/headpose.md). data.seed follows the run's seed.
# Schema and defaults: nodgaze.headpose.io.sequences.SyntheticSequences (the generator's fields: seed,
# scripts, frames, width, height, distance_mm, noise_scale, hole_scale, shape_std, identity, deform_mm,
# asymmetry_mm, skull_bump_mm, ...; sequences, max_frames).
defaults:
  - rgbd_synthetic_schema
  - _self_
root: ${paths.cache_dir}
seed: ${seed}
