# CLGM multitask network (thesis §5.6, Fig. 5.2, App. A1): encoder -> alpha (+ head pose), s, t -> geometric decoder
# (eq. 5.4-5.5) over the CLGM artefact ${clgm}; multitask loss eq. 5.6 (w_l px, w_g rad)
_target_: nodgaze.gaze.module.GazeModule
net:
  _target_: nodgaze.gaze.nets.CLGMNet
  clgm: ${clgm}
  in_channels: 1
  image_hw: [36, 60]
  hidden: 128                   # GPU: 256
  geo_hidden: 64
  channels: [16, 16, 32, 32]    # CPU size; thesis-size GPU runs: model.net.channels=[32,32,64,64] model.net.pool_after=[1,3]
  pool_after: [0, 2]
  dropout: 0.2
w_l: 0.05
w_g: 1.0
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 1.0e-3
  weight_decay: 1.0e-5
scheduler:
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  _partial_: true
  T_max: ${trainer.max_epochs}
num_logged_images: 32
