# PROJECT_ROOT is set by the root shims to the repository folder, so runs work from any cwd.
root_dir: ${oc.env:PROJECT_ROOT,.}
data_dir: ${paths.root_dir}/data
cache_dir: ${paths.data_dir}/cache
log_dir: ${paths.root_dir}/outputs
output_dir: ${hydra:runtime.output_dir}
# real models and sample files (UnityEyes assets, SFM face model, fixtures); read, never copied
shared_dir: ${oc.env:NODGAZE_SHARED,${paths.root_dir}/../shared}
