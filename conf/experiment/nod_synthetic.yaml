# @package _global_
# python evaluate.py experiment=nod_synthetic  — nod/shake detection, leave-one-person-out on the embedded synthetic conversations (thesis §4.6.1, Tab. 4.2, Fig. 4.10-4.13; SPEC §7)
# m sweep (Tab. 4.2 / Fig. 4.10): python evaluate.py -m experiment=nod_synthetic nod.m=1,3,5,7 && python -m nodgaze.nod.report <sweep_dir>
# full size (about 20x the default; tens of minutes on 2 cores): python evaluate.py experiment=nod_synthetic nod.generator.n_persons=12 nod.generator.duration_s=600 nod.max_pos=4000 'nod.grid.linear.C=[0.001,0.01,0.1,1.0]' 'nod.grid.rbf.C=[0.1,1.0,10.0,100.0]' 'nod.grid.rbf.gamma=[0.001,0.005,0.02,0.05]'
defaults:
  - override /data: pose_sequences
  - override /task: nod_loso
task_name: nod_synthetic
tags: [nod, synthetic]

nod:
  source: synthetic
  generator:               # synthetic conversations (nodgaze.synth.motion), cached under paths.cache_dir
    n_persons: 8
    duration_s: 120.0
    seed: 0
    noise: headfusion      # tracker-noise preset: headfusion (measured from HeadFusion on the synthetic RGB-D benchmark, default) | assumed (the earlier assumption); nodgaze.synth.motion.noise_presets
    params: {}             # any MotionConfig field, added with +: +nod.generator.params.rock_rate=[6.0,6.0]; noise fields: +nod.generator.params.noise.rot_jitter_deg=0.5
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
