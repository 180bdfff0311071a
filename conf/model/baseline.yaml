# Baseline gaze regressor: eye image + head pose -> gaze pitch/yaw (thesis §5.7.3, Fig. 5.5b)
_target_: nodgaze.gaze.module.GazeRegressionModule
net:
  _target_: nodgaze.gaze.nets.BaselineGazeNet
  in_channels: 1
  image_hw: [36, 60]
  hidden: 128                   # GPU: 256
  channels: [16, 16, 32, 32]    # CPU size; thesis-size GPU runs: model.net.channels=[32,32,64,64] model.net.pool_after=[1,3]
  pool_after: [0, 2]
  dropout: 0.2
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
