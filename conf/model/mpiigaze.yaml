# MPIIGaze network (Zhang et al. 2015; contrast of thesis §5.7.3): LeNet-style, head pose after the FC layer
_target_: nodgaze.gaze.module.GazeRegressionModule
net:
  _target_: nodgaze.gaze.nets.MPIIGazeNet
  in_channels: 1
  image_hw: [36, 60]
  hidden: 500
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
