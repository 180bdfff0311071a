# python evaluate.py task=inspect_data data=columbiagaze data.root=/path/to/ColumbiaGaze
# python train.py data=columbiagaze data.root=/path/to/ColumbiaGaze data.fold=0   (5-fold by subject: -m data.fold=0,1,2,3,4)
# ColumbiaGaze (thesis §6.6.1-6.6.2): dlib eye crops, labels from the filenames (sign conventions:
# docs/datasets.md); data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - common/mix@_here_
  - _self_
root: ${paths.data_dir}/ColumbiaGaze
source:
  name: columbiagaze
  reader:
    eyes: [left, right]
    mirror_right: true
    yaw_sign: 1.0
    pitch_sign: 1.0
    predictor_path: null   # null: shape_predictor_68_face_landmarks.dat of face-recognition-models
    upsample: 1
synthetic:
  gaze_range_deg: [15.0, 45.0]
  head_range_deg: [5.0, 30.0]
protocol: kfold
num_folds: 5
fold: 0
val_subjects: 1
