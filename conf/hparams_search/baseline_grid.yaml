# @package _global_
# python train.py -m hparams_search=baseline_grid — grid over learning rate and batch size (basic sweeper);
# compare runs with: tensorboard --logdir outputs/train/multiruns
hydra:
  sweeper:
    params:
      model.optimizer.lr: 3e-4,1e-3,3e-3
      data.batch_size: 32,64
