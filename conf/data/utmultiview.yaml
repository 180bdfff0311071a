# python evaluate.py task=inspect_data data=utmultiview data.root=/path/to/UTMultiview
# python train.py data=utmultiview data.root=/path/to/UTMultiview data.fold=0   (3-fold by subject: -m data.fold=0,1,2)
# UTMultiview (thesis §5.7.1, Sugano et al. 2014): train on the synthesised views of the training subjects,
# test on the real 'test' images of the held-out third; data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - common/reader@test_source
  - common/mix@_here_
  - _self_
root: ${paths.data_dir}/UTMultiview
source:
  name: utmultiview
  reader:
    folders: [synth]
    eyes: [left, right]
    mirror_right: true
test_source:
  name: utmultiview
  reader: ${data.source.reader}
  overrides:
    folders: [test]
refine: histeq
synthetic:
  gaze_range_deg: [55.0, 70.0]
  head_range_deg: [30.0, 40.0]
protocol: kfold
num_folds: 3
fold: 0
val_subjects: 1
