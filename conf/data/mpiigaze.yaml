# python evaluate.py task=inspect_data data=mpiigaze data.root=/path/to/MPIIGaze
# python train.py data=mpiigaze data.root=/path/to/MPIIGaze data.fold=0   (15-fold LOSO: -m data.fold=range(15))
# MPIIGaze normalized eyes (thesis §6.6.1-6.6.2), evaluation subset, right eyes mirrored; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/MPIIGaze
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: mpiigaze
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  reader:
    eyes: [left, right]
    use_eval_subset: true
    mirror_right: true
protocol: loso
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
