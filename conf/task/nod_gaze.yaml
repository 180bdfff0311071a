# Gaze as a nod feature (thesis §7.2 future work; docs/nod.md): gaze features on and off in one run.
defaults:
  - task_schema
  - _self_
name: nod_gaze
fn: nodgaze.nod.tasks.evaluate_gaze_feature
