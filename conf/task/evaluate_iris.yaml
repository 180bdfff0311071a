# Iris-centre localisation of a trained CLGM / MTL checkpoint (thesis §5.7.4, Tab. 5.1)
defaults:
  - task_schema
  - _self_
name: evaluate_iris
fn: nodgaze.gaze.tasks.evaluate_iris
