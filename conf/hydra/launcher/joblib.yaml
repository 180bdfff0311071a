# Parallel local sweeps (hydra-joblib-launcher, a base dependency): the jobs of a multirun run n_jobs at a time
# in worker processes, each in its own outputs/<task>/multiruns/<stamp>/<n>/ folder (docs/scaling.md):
#   python evaluate.py -m experiment=nod_synthetic nod.m=1,3,5,7 hydra/launcher=joblib hydra.launcher.n_jobs=4
# Replaces the plugin's own `joblib` option (same fields, JobLibLauncherConf) with this project's defaults.
_target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
n_jobs: 2               # concurrent jobs (-1: one per CPU). Each job's torch/OpenMP threads share the cores: set OMP_NUM_THREADS=cores/n_jobs
backend: null           # null: loky (processes)
prefer: processes
require: null
verbose: 0
timeout: null
pre_dispatch: 2*n_jobs
batch_size: auto
temp_folder: null
max_nbytes: null
mmap_mode: r
