# @package _global_
# python evaluate.py -m experiment=redftadap_mpiigaze data.root=/path/to/MPIIGaze data.fold="range(15)"  — few-shot adaptation via gaze redirection on MPIIGaze, leave-one-subject-out (thesis Tab. 6.2, 6.4, 6.6, Fig. 6.6); then python -m nodgaze.core.aggregate outputs/redftadap_mpiigaze/multiruns/<stamp>
# continuous redirection angles [-10, 10] x [-15, 15] (§6.6.4); synthetic pairs histogram-equalised to match MPIIGaze (§6.7.5)
defaults:
  - /adaptation: default
  - /redirection: default
  - override /data: mpiigaze
  - override /model: gazenet
  - override /task: adaptation
  - override /callbacks: default
task_name: redftadap_mpiigaze
tags: [adaptation, redirection, mpiigaze]
optimized_metric: val/angular_error_deg
redirection:
  data:
    source:
      refine: histeq
trainer:
  max_epochs: 12
callbacks:
  rich_progress_bar: null
  model_summary: null
  early_stopping: null
