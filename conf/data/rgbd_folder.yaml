# A generic RGB-D sequence folder (nodgaze.headpose.io.rgbd_folder; layout in its docstring and docs/headpose.md):
# root = one sequence folder (with intrinsics.yaml) or a folder of such folders.
source: rgbd_folder
root: ${paths.data_dir}/rgbd
sequences: null
max_frames: null
