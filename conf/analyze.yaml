# python analyze.py [input=PATH] hydra.run.dir=D  — a recording (RGB-D folder | BIWI sequence | video file)
# -> D/timeline.json, timeline.csv, <name>.pose.csv, <name>.gestures.csv, <name>_analysis.mp4, summary.png,
# metrics.json (docs/analysis.md). No input: the embedded synthetic conversation, with errors against its truth.
defaults:
  - _self_
  - paths: default
  - hydra: default
  - headpose: default
  - analysis: default
  - task: task_schema   # types the task below (its name and fn; the schema has no defaults to merge)

task_name: analyze
tags: [analysis]
input: null          # an RGB-D sequence folder (intrinsics.yaml), a BIWI sequence folder (depth.cal) or a video file
seed: 0
task:
  name: analyze
  fn: nodgaze.analysis.tasks.analyze_recording
