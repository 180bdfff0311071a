# Where a run reads and writes. Schema and every default: nodgaze.core.schemas.PathsConfig:
# root_dir    the repository folder ($PROJECT_ROOT, set by the root shims, so runs work from any cwd)
# data_dir    <root_dir>/data; cache_dir: <data_dir>/cache (the content-keyed cache, docs/ARCHITECTURE.md "Caches")
# log_dir     <root_dir>/outputs; output_dir: the run's folder (hydra.run.dir)
# shared_dir  the real models and sample files (UnityEyes assets, SFM face model, fixtures; $NODGAZE_SHARED,
#             else <root_dir>/../shared); read, never copied
defaults:
  - paths_schema
  - _self_
