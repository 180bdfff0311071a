model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  monitor: ${optimized_metric}
  mode: min
  save_last: false
  auto_insert_metric_name: false
# the latest state after every epoch (ModelCheckpoint's own save_last only follows improvements):
# what ckpt_path=last resumes from
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  every_n_epochs: 1
  enable_version_counter: false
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
# plain hyper-parameters + a "nodgaze" provenance section in every checkpoint (safe weights_only loading)
checkpoint_provenance:
  _target_: nodgaze.core.checkpoints.CheckpointProvenance
  _recursive_: false
  model_config: ${model}
# randomness per epoch from (seed, epoch): ckpt_path=last resumes to the same result
epoch_seed:
  _target_: nodgaze.core.callbacks.EpochSeed
  seed: ${seed}
