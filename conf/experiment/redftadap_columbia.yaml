# @package _global_
# python evaluate.py -m experiment=redftadap_columbia data.root=/path/to/ColumbiaGaze data.fold=0,1,2,3,4  — few-shot adaptation via gaze redirection on ColumbiaGaze, 5-fold by subject (thesis Tab. 6.1, 6.3, 6.5); then python -m nodgaze.core.aggregate outputs/redftadap_columbia/multiruns/<stamp>
# ColumbiaGaze's labels are discrete (gaze pitch -10/0/10, yaw -15..15 in 5-degree steps), so the redirection angles are discrete ±5/±10/±15 (§6.6.4)
defaults:
  - /adaptation: default
  - /redirection: default
  - override /data: columbiagaze
  - override /model: gazenet
  - override /task: adaptation
  - override /callbacks: default
task_name: redftadap_columbia
tags: [adaptation, redirection, columbiagaze]
optimized_metric: val/angular_error_deg
adaptation:
  dg:
    mode: discrete
trainer:
  max_epochs: 12
callbacks:
  rich_progress_bar: null
  model_summary: null
  early_stopping: null
