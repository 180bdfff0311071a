# @package _global_
# python evaluate.py experiment=redftadap_synthetic hydra.run.dir=D  — few-shot adaptation via gaze redirection (thesis ch. 6, Tab. 6.1/6.2, 6.5/6.6) on the embedded real-like subjects: GazeNet, redirection net + DA, LinAdap, SVRAdap, FTAdap, DiffNet, RedFTAdap(-noDA), n = 1, 5, 9
# t curve (Fig. 6.6): python evaluate.py -m experiment=redftadap_synthetic adaptation.t=0,5,10,25,50,100 adaptation.methods=[redftadap] adaptation.ns=[9] ; python -m nodgaze.core.aggregate outputs/redftadap_synthetic/multiruns/<stamp>
defaults:
  - /adaptation: default
  - /redirection: default
  - override /data: synthetic
  - override /model: gazenet
  - override /task: adaptation
  - override /callbacks: default
task_name: redftadap_synthetic
tags: [adaptation, redirection, synthetic]
optimized_metric: val/angular_error_deg
data:
  source:
    num_subjects: 16
    samples_per_subject: 200
  val_subjects: 2
  test_subjects: 6
trainer:
  max_epochs: 12
callbacks:
  rich_progress_bar: null
  model_summary: null
  early_stopping: null
