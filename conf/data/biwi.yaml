# BIWI Kinect Head Pose Database (nodgaze.headpose.io.biwi): root = the hpdb folder (sequences 01..24)
# or one sequence folder. Rotation-only evaluation (head-frame alignment protocol in the reader's docstring).
source: biwi
root: ${paths.data_dir}/biwi/hpdb
sequences: null     # null = every folder with a depth.cal; or e.g. ["01", "02"]
max_frames: null
