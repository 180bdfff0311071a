# Nod detection, cross-dataset (thesis §4.6.2): train on nod.train_root, test on nod.test_root.
defaults:
  - task_schema
  - _self_
name: nod_cross
fn: nodgaze.nod.tasks.evaluate_cross_dataset
