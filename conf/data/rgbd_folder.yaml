# A generic RGB-D sequence folder (nodgaze.headpose.io.rgbd_folder; layout in its docstring and docs/headpose.md):
# root = one sequence folder (with intrinsics.yaml) or a folder of such folders.
# Schema: nodgaze.headpose.io.sequences.RGBDFolderSequences (sequences, max_frames).
defaults:
  - rgbd_folder_schema
  - _self_
root: ${paths.data_dir}/rgbd
