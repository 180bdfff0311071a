# Cross-generator validation of the nod detector: generator settings held out in turn; selects, trains and saves the shipped model.
defaults:
  - task_schema
  - _self_
name: nod_crossgen
fn: nodgaze.nod.tasks.evaluate_settings
