# Few-shot gaze adaptation via redirection, the whole protocol in one run (thesis ch. 6; docs/adaptation.md).
defaults:
  - task_schema
  - _self_
name: adaptation
fn: nodgaze.adaptation.tasks.evaluate_adaptation
