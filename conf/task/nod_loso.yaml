# Nod detection, leave-one-person-out (thesis §4.6.1) on synthetic conversations or a CSV folder.
defaults:
  - task_schema
  - _self_
name: nod_loso
fn: nodgaze.nod.tasks.evaluate_persons
