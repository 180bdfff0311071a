# SLURM sweeps through Hydra's submitit launcher (pip install -e '.[cluster]'; docs/scaling.md): one SLURM job
# per sweep job (a job array), each writing into its outputs/<task>/multiruns/<stamp>/<n>/ folder.
#   python train.py -m experiment=clgm_utmultiview data.root=PATH data.fold=0,1,2 trainer=gpu hydra/launcher=submitit_slurm hydra.launcher.partition=gpu
#   DDP inside each job (G GPUs on K nodes): trainer=ddp trainer.devices=G trainer.num_nodes=K hydra.launcher.nodes=K hydra.launcher.tasks_per_node=G hydra.launcher.gpus_per_node=G
# Lightning reads the SLURM environment (SLURM_PROCID, ...) of each task: one task per GPU, no extra launcher.
# The plugin's SlurmQueueConf with this project's defaults (set partition / account for your cluster).
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # sbatch scripts and SLURM logs, inside the sweep folder
timeout_min: 240        # per job; a Lightning run resumes with ckpt_path=last after a timeout
cpus_per_task: 8        # DataLoader workers + eye rendering (data.num_workers)
gpus_per_node: 1
tasks_per_node: 1       # = gpus_per_node for DDP (one process per GPU)
mem_gb: 32
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
partition: null         # your cluster's GPU partition, e.g. hydra.launcher.partition=gpu
qos: null
comment: null
constraint: null
exclude: null
gres: null              # e.g. gpu:a100:1 where the cluster asks for typed GPUs instead of gpus_per_node
cpus_per_gpu: null
gpus_per_task: null
mem_per_gpu: null
mem_per_cpu: null
account: null
signal_delay_s: 120     # SIGUSR1 this long before the time limit
max_num_timeout: 0      # resubmissions after a timeout (raise it together with ckpt_path=last)
additional_parameters: {}
array_parallelism: 64   # SLURM jobs of one sweep running at once
setup: null             # shell lines before srun, e.g. ["source .venv/bin/activate"]
