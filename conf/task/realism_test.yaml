# Subjective realism test of redirected eyes: a local page of real/redirected pairs (thesis §6.7.6).
defaults:
  - task_schema
  - _self_
name: realism_test
fn: nodgaze.redirection.realism.run_realism_test
