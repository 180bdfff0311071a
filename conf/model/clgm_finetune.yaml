# A gaze net initialised from a trained checkpoint (fine-tuning; experiment=clgm_analysis): its kind, config and
# weights, the CLGM artefact included, from model.net.path (nodgaze.gaze.loading.net_from_checkpoint); trained
# with the multitask loss (eq. 5.6), w_l px, w_g rad (w_l = 0 on sources without landmarks)
_target_: nodgaze.gaze.module.GazeModule
net:
  _target_: nodgaze.gaze.loading.net_from_checkpoint
  path: ${paths.root_dir}/src/nodgaze/gaze/models/clgm_synthetic.pt
w_l: 0.0
w_g: 1.0
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 3.0e-4
  weight_decay: 1.0e-5
scheduler:
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  _partial_: true
  T_max: ${trainer.max_epochs}
num_logged_images: 32
