# Lightning DDP on CPU: 2 processes, gloo backend (tests, a laptop); docs/scaling.md
defaults:
  - ddp
accelerator: cpu
devices: 2
sync_batchnorm: false  # torch's SyncBatchNorm runs on GPUs only
