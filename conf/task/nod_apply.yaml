# Apply a nod/shake detector (nod.model, default: the shipped one) to one pose CSV (nod.input): writes <name>.gestures.csv + a plot.
defaults:
  - task_schema
  - _self_
name: nod_apply
fn: nodgaze.nod.tasks.detect_gestures
