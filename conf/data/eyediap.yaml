# python evaluate.py task=inspect_data data=eyediap data.root=/path/to/EYEDIAP
# python train.py data=eyediap data.root=/path/to/EYEDIAP data.fold=0                 (CS: train SP-CS, test SP-CS + MP-CS)
# python train.py -m data=eyediap data.target=FT data.fold="range(16)"                   (FT: train SP-FT, test SP-FT + MP-FT)
# Eyediap person-independent protocol (thesis §5.7.1): leave one person out, cross-session test; eyes
# rectified to a frontal virtual camera; data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - common/reader@test_source
  - common/mix@_here_
  - _self_
root: ${paths.data_dir}/EYEDIAP
target: CS   # CS | FT: the sessions' condition (read by the interpolations below, not by the DataModule)
_vars_: [target, test_breakdown]
source:
  name: eyediap
  reader:
    sessions: ["SP-${data.target}"]
    conditions: null
    eyes: [left, right]
    frame_step: 15
    mirror_right: true
    focal_norm: 960.0
    distance_norm: 600.0
    head_axes: [1.0, 1.0, 1.0]
    extrinsics: camera_to_world   # X_cam = R^T (X_world - T); checked by eye_reprojection_px_median
test_source:
  name: eyediap
  reader: ${data.source.reader}
  overrides:
    sessions: ["SP-${data.target}", "MP-${data.target}"]
test_breakdown:   # the test split per session type (Fig. 5.6b's SP and MP columns): test_{SP,MP}_angular_error_deg
  SP:
    sessions: ["SP-${data.target}"]
  MP:
    sessions: ["MP-${data.target}"]
refine: blur
synthetic:
  gaze_range_deg: [35.0, 40.0]
  head_range_deg: [20.0, 30.0]
protocol: loso
fold: 0
val_subjects: 1
