# @package _global_
# shared by the debug configs: no multiprocessing, quick logging
task_name: debug
callbacks:
  early_stopping: null
trainer:
  max_epochs: 1
  accelerator: cpu
  devices: 1
  detect_anomaly: true
data:
  num_workers: 0
