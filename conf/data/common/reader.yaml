# Base of a dataset-reader source (not a data= choice): included as `common/reader@source` (and
# `@test_source`); the dataset config adds `name:` and `reader:` (nodgaze.data.sources.load_dataset).
_target_: nodgaze.data.sources.load_dataset
_partial_: true
root: ${data.root}
on_error: ${data.on_error}
cache_dir: ${paths.cache_dir}
verify: fast   # fast: size + mtime (SHA-256 when the mtime moved); full: re-hash every source
