# @package _global_
# python evaluate.py experiment=redirection_da_synthetic hydra.run.dir=D  — the redirection net pre-trained on synthetic pairs (eq. 6.4), then adapted to synthetic without pairs (thesis §6.4.3: cycle loss eq. 6.5 on the image encoder, gaze loss eq. 6.6 through the frozen GazeNet on the head-pose and dg branches): D/redirection_grid_real{,_noda}.png, da_val_* losses
defaults:
  - /adaptation: default
  - /redirection: default
  - override /data: synthetic
  - override /model: gazenet
  - override /task: redirection
  - override /callbacks: default
task_name: redirection_da_synthetic
tags: [redirection, domain_adaptation, synthetic]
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
