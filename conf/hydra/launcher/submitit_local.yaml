# The submitit launcher on this machine (no SLURM): the same code path as submitit_slurm, jobs as local processes;
# for checking a sweep before sending it to the cluster (docs/scaling.md).
#   python evaluate.py -m experiment=nod_synthetic nod.m=1,3 hydra/launcher=submitit_local
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 60
cpus_per_task: null
gpus_per_node: 0
tasks_per_node: 1
mem_gb: null
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
