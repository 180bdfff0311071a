# python evaluate.py task=inspect_data data=<name> data.root=<path> hydra.run.dir=D
# Reads the dataset through its reader (and the verified cache), writes D/metrics.json (counts, image
# size, mean gaze/head pitch/yaw in degrees, docs/conventions.md) and D/samples.png (a grid of samples, gaze drawn).
name: inspect_data
fn: nodgaze.data.tasks.inspect_data
num_images: 32
seed: 0
