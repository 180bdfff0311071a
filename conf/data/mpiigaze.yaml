# python evaluate.py task=inspect_data data=mpiigaze data.root=/path/to/MPIIGaze
# python train.py data=mpiigaze data.root=/path/to/MPIIGaze data.fold=0   (15-fold LOSO: -m data.fold="range(15)")
# MPIIGaze normalized eyes (thesis §6.6.1-6.6.2), evaluation subset, right eyes mirrored; data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - common/mix@_here_
  - _self_
root: ${paths.data_dir}/MPIIGaze
source:
  name: mpiigaze
  reader:
    eyes: [left, right]
    use_eval_subset: true
    mirror_right: true
synthetic:
  gaze_range_deg: [25.0, 35.0]
  head_range_deg: [15.0, 25.0]
protocol: loso
fold: 0
val_subjects: 1
