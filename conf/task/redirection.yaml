# Train the gaze redirection net on synthetic pairs, optionally adapt it to cfg.data (thesis §6.4).
defaults:
  - task_schema
  - _self_
name: redirection
fn: nodgaze.redirection.tasks.train_redirection
