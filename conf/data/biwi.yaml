# BIWI Kinect Head Pose Database (nodgaze.headpose.io.biwi): root = the hpdb folder (sequences 01..24)
# or one sequence folder. Rotation-only evaluation (head-frame alignment protocol in the reader's docstring).
# Schema: nodgaze.headpose.io.sequences.BiwiSequences (sequences: null = every folder with a depth.cal; max_frames).
defaults:
  - biwi_schema
  - _self_
root: ${paths.data_dir}/biwi/hpdb
