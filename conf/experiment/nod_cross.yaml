# @package _global_
# python evaluate.py experiment=nod_cross nod.train_root=<folder A> nod.test_root=<folder B>  — cross-dataset: train on one folder of pose/gesture pairs, test on another (thesis §4.6.2, Tab. 4.3)
defaults:
  - override /data: pose_sequences
  - override /task: nod_cross
task_name: nod_cross
tags: [nod, cross]

nod:
  train_root: null
  test_root: null
  m: 3                     # frame gap of the relative transform (thesis best: 3 and 5, §4.6.1)
  half_window: 15          # 2*15+1 = 31-frame Gaussian window (§4.5.3)
  sigma: null              # Gaussian sigma in frames; null = half_window / 2 (not given in the thesis)
  eps: 1.0e-4              # stabiliser of ((I - R) + eps I) X = T (§4.4.2)
  d_max: 1000.0            # axis distance (mm) for R = I, T != 0 and the clip of huge distances
  max_gap: 3               # untracked runs up to this length are interpolated for the features
  feature_sets: [baseline, relrot, relrot_axisdist]
  kernels: [linear, rbf]
  primary_features: relrot_axisdist   # used for shake, online and the saved model
  primary_kernel: rbf
  grid:                    # grid search, 5-fold CV on the training set (§4.5.3)
    linear: {C: [0.01, 0.1, 1.0]}
    rbf: {C: [1.0, 10.0], gamma: [0.005, 0.02]}
  cv: 5
  neg_ratio: 3.2           # negatives per positive (thesis: 10000 / 3100)
  transition: 7            # frames dropped around onsets/offsets for training (§4.5.6)
  min_len: 7               # detections shorter than this are removed (§4.4.3)
  max_pos: 2000            # cap on positive training frames per fold (speed)
  thresholds: [0.1, 0.25, 0.5]   # event-matching overlap F thresholds (eq. 4.12); 0.1 is the thesis's
  viewpoint_angles: [10.0, 20.0, 30.0]   # simulated camera change (Fig. 4.12)
  viewpoint_axes: [pitch, roll]
  shake: true              # nod / shake / none detector (beyond the thesis)
  online: true             # causal detector + latency (beyond the thesis)
  save_model: true         # <run dir>/nod_model.joblib for task nod_apply
  plots: true
  random_state: 0
