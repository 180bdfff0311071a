# python analyze.py [input=PATH] hydra.run.dir=D  — a recording (RGB-D folder | BIWI sequence | video file)
# -> D/timeline.json, timeline.csv, <name>.pose.csv, <name>.gestures.csv, <name>_analysis.mp4, summary.png,
# metrics.json (docs/analysis.md). No input: the embedded synthetic conversation, with errors against its truth.
defaults:
  - paths: default
  - hydra: default
  - headpose: default
  - analysis: default
  - _self_

# HeadFusion's model-update rate in the analysis (docs/analysis.md "Speed"): the head model is fused from every
# frame for the first 60 reconstruction frames (the thesis: 300), then every 5th as in the thesis. Measured on
# the embedded session (p1, p2): the same head-pose error, ~30 % less CPU per frame.
headpose:
  schedule:
    fuse_all_until: 60

task_name: analyze
tags: [analysis]
input: null          # an RGB-D sequence folder (intrinsics.yaml), a BIWI sequence folder (depth.cal) or a video file
seed: 0
task:
  name: analyze
  fn: nodgaze.analysis.tasks.analyze_recording
