# GazeNet, the generic estimator of few-shot adaptation (thesis §6.6.2): VGG16-style features + head pose.
# CPU default width 0.125 (8..64 channels); the thesis's size on a GPU: model=gazenet_full
_target_: nodgaze.gaze.gazenet.GazeNetModule
net:
  _target_: nodgaze.gaze.gazenet.GazeNet
  in_channels: 1
  image_hw: [36, 60]
  width: 0.125          # multiplies VGG16's 64/128/256/512/512 channels
  blocks: [2, 2, 3, 3, 3]
  hidden: null          # null: 4096 * width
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
