# Gaze models (thesis ch. 5): optional synthetic pretraining (+ CLGM correction), fit on the mixed batches, test.
defaults:
  - task_schema
  - _self_
name: fit_test
fn: nodgaze.gaze.tasks.fit_test_gaze
