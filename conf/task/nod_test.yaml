# Test a saved nod model (default: the shipped one) on a folder of pose/gesture pairs, without training on it.
defaults:
  - task_schema
  - _self_
name: nod_test
fn: nodgaze.nod.tasks.test_model
