# python evaluate.py task=inspect_data data=utmultiview data.root=/path/to/UTMultiview
# python train.py data=utmultiview data.root=/path/to/UTMultiview data.fold=0   (3-fold by subject: -m data.fold=0,1,2)
# UTMultiview (thesis §5.7.1, Sugano et al. 2014): train on the synthesised views of the training subjects,
# test on the real 'test' images of the held-out third; data/README.md
_target_: nodgaze.data.GazeDataModule
root: ${paths.data_dir}/UTMultiview
on_error: raise
source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: utmultiview
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  reader:
    folders: [synth]
    eyes: [left, right]
    mirror_right: true
test_source:
  _target_: nodgaze.data.sources.load_dataset
  _partial_: true
  name: utmultiview
  root: ${data.root}
  on_error: ${data.on_error}
  cache_dir: ${paths.cache_dir}
  reader: ${data.source.reader}
  overrides:
    folders: [test]
protocol: kfold
num_folds: 3
fold: 0
val_subjects: 1
split_seed: 0
batch_size: 64
num_workers: 0
pin_memory: false
