# Few-shot gaze adaptation via redirection, the whole protocol in one run (thesis ch. 6; docs/adaptation.md).
name: adaptation
fn: nodgaze.adaptation.tasks.evaluate_adaptation
