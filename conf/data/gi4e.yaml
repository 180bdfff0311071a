# python evaluate.py task=inspect_data data=gi4e data.root=/path/to/GI4E
# GI4E iris centres (thesis §5.7.4, Tab. 5.1): evaluation only — no gaze labels (has_gaze false), iris
# centre at landmark 16; every subject is in the test split; data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - _self_
root: ${paths.data_dir}/GI4E
source:
  name: gi4e
  reader:
    eyes: [left, right]
    mirror_right: true
    labels_file: null   # null: any .txt under root whose lines are "xxx_yy.png" + 12 coordinates
    equalize: true
    crop_from: dlib     # dlib: dlib's 68-point eye corners place the crops (thesis §5.7.4) | labels: the labelled corners
    predictor_path: null   # null: shape_predictor_68_face_landmarks.dat of the face-recognition-models package
protocol: test_only
