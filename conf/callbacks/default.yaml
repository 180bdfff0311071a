model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  monitor: ${optimized_metric}
  mode: min
  save_last: true
  auto_insert_metric_name: false
early_stopping:
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: ${optimized_metric}
  mode: min
  patience: 100
rich_progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
model_summary:
  _target_: lightning.pytorch.callbacks.RichModelSummary
  max_depth: 1
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
