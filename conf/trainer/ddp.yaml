# Lightning DDP (docs/scaling.md): one process per device, gradients all-reduced; the GazeDataModule's
# loaders are sharded by rank by Lightning (use_distributed_sampler, the default), mixed batches included.
#   N GPUs on one machine: python train.py trainer=ddp trainer.devices=N
#   several nodes (SLURM): python train.py -m trainer=ddp trainer.devices=G trainer.num_nodes=K hydra/launcher=slurm hydra.launcher.nodes=K hydra.launcher.tasks_per_node=G hydra.launcher.gpus_per_node=G
#   CPU, 2 processes, gloo (what the test runs): python train.py trainer=ddp_cpu
defaults:
  - default
strategy: ddp          # the gloo backend on CPU, nccl on GPU (Lightning picks it)
accelerator: gpu
devices: 4
num_nodes: 1
sync_batchnorm: true   # BatchNorm statistics over all ranks (GPU only: torch's SyncBatchNorm has no CPU kernel)
use_distributed_sampler: true
