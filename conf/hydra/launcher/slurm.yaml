# SLURM sweeps through Hydra's submitit launcher (pip install -e '.[cluster]'; docs/scaling.md): one SLURM job
# per sweep job (a job array), each writing into its outputs/<task>/multiruns/<stamp>/<n>/ folder.
#   python train.py -m experiment=clgm_utmultiview data.root=PATH data.fold=0,1,2 trainer=gpu hydra/launcher=slurm hydra.launcher.partition=gpu
#   DDP inside each job (G GPUs on K nodes): trainer=ddp trainer.devices=G trainer.num_nodes=K hydra.launcher.nodes=K hydra.launcher.tasks_per_node=G hydra.launcher.gpus_per_node=G
# Lightning reads the SLURM environment (SLURM_PROCID, ...) of each task: one task per GPU, no extra launcher.
# A diff of the plugin's own option `submitit_slurm` (SlurmQueueConf: every field and its default, typos refused),
# named apart from it so that Hydra never matches a file to a schema by name. Set partition / account for your cluster.
defaults:
  - submitit_slurm
  - _self_
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # sbatch scripts and SLURM logs, inside the sweep folder
timeout_min: 240        # per job; a Lightning run resumes with ckpt_path=last after a timeout
cpus_per_task: 8        # DataLoader workers + eye rendering (data.num_workers)
gpus_per_node: 1
mem_gb: 32
array_parallelism: 64   # SLURM jobs of one sweep running at once
