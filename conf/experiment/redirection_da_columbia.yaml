# @package _global_
# python evaluate.py experiment=redirection_da_columbia data.root=/path/to/ColumbiaGaze hydra.run.dir=D  — the redirection net pre-trained on synthetic pairs (eq. 6.4), then adapted to columbiagaze without pairs (thesis §6.4.3: cycle loss eq. 6.5 on the image encoder, gaze loss eq. 6.6 through the frozen GazeNet on the head-pose and dg branches): D/redirection_grid_real{,_noda}.png, da_val_* losses
defaults:
  - /adaptation: default
  - /redirection: default
  - override /data: columbiagaze
  - override /model: gazenet
  - override /task: redirection
  - override /callbacks: default
task_name: redirection_da_columbia
tags: [redirection, domain_adaptation, columbiagaze]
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
