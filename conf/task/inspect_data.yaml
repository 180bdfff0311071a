# python evaluate.py task=inspect_data data=<name> data.root=<path> hydra.run.dir=D
# Reads the dataset through its reader (and the verified cache), writes D/metrics.json (counts, image
# size, mean gaze/head pitch/yaw in degrees, docs/conventions.md) and D/samples.png (a grid of samples, gaze drawn).
# Schema and defaults: nodgaze.data.tasks.InspectDataTaskConfig: num_images (samples in the grid), seed (which)
defaults:
  - inspect_data_schema
  - _self_
name: inspect_data
fn: nodgaze.data.tasks.inspect_data
