# The nod detector, its event decoding and its evaluation protocols (thesis ch. 4; docs/nod.md).
# Every default of the nod experiments lives here or, for an estimator's parameter, in that estimator's
# signature (listed below); conf/nod/<name>.yaml and conf/experiment/nod_*.yaml are diffs of it. Built by hydra.utils.instantiate (nodgaze.nod.config.nod_settings): a wrong key or value
# fails at start naming the config path and the allowed values.
defaults:
  - estimator_defaults   # the estimators' own defaults (registered from their signatures; below)
  - _self_
_target_: nodgaze.nod.config.NodSettings
source: folder             # folder (data.root holds <name>.pose.csv + <name>.gestures.csv pairs) | synthetic
generator:                 # synthetic conversations (nodgaze.synth.motion), cached under paths.cache_dir
  n_persons: 8
  duration_s: 120.0
  seed: 0
  setting: classic         # named generator setting: nodgaze.synth.motion.settings (classic = the thesis-style benchmark)
  noise: headfusion        # tracker-noise preset: headfusion (measured from HeadFusion) | assumed | noisy; null = the setting's
  params: {}               # any MotionConfig field, added with +: +nod.generator.params.rock_rate=[6.0,6.0]
input: null                # nod_apply: the <name>.pose.csv to annotate
model: null                # nod_apply / nod_test: a saved nod model (.skops); null = the shipped default model
train_root: null           # nod_apply: train on this folder instead; nod_cross: the training folder
test_root: null            # nod_cross: the test folder
export: null               # nod_crossgen: also write the selected model here (the shipped one: src/nodgaze/nod/models/nod_default.skops)
# The estimators' parameters: their defaults are the signatures of nodgaze.nod.features.PoseFeatures,
# nodgaze.nod.detector.NodDetector (and DEFAULT_GRID) and nodgaze.nod.temporal.TemporalNodDetector, merged in
# from the registry's estimator_defaults node (written once; `--cfg job` shows the values); override as
# any key: nod.m=5 nod.grid.rbf.C=[1.0,10.0,100.0] nod.cnn.epochs=30
#   m             frame gap of the relative transform (thesis best: 3 and 5, §4.6.1)
#   half_window   2*15+1 = 31-frame Gaussian window (§4.5.3)
#   sigma         Gaussian sigma in frames; null = half_window / 2 (not given in the thesis)
#   eps           stabiliser of ((I - R) + eps I) X = T (§4.4.2)
#   d_max         axis distance (mm) for R = I, T != 0 and the clip of huge distances
#   max_gap       untracked runs up to this length are interpolated for the features
#   fps           model rate: sequences at other rates are resampled for the features
#   grid          grid search, 5-fold CV on the training set (§4.5.3)
#   cv            folds of the grid search's cross-validation
#   neg_ratio     negatives per positive (thesis: 10000 / 3100)
#   transition    frames dropped around onsets/offsets for training (§4.5.6)
#   min_len       detections shorter than this are removed (§4.4.3)
#   max_pos       cap on positive training frames per fold (speed)
#   positives     training positives: obvious gestures only (§4.5.6) | all (subtle ones too; beyond the thesis)
#   smooth        event decoding (nodgaze.nod.decoding): moving average of the margins, frames
#   threshold_on  hysteresis: an event needs margin > threshold_on somewhere ...
#   threshold_off ... and lasts while margin > threshold_off; smooth 1 and both 0 is the thesis's rule
#   random_state  seed of the negatives' draw, the CV folds and the CNN
#   cnn           the temporal CNN over the relative-rotation signals (beyond the thesis): channels, epochs,
#                 crop (frames per training crop), batch_size, lr, augment (amplitude scaling x0.6-1.6 of the angles)
feature_sets: [baseline, relrot, relrot_axisdist]
kernels: [linear, rbf]
primary_features: relrot_axisdist   # used for shake, online and the saved model
primary_kernel: rbf
gaze_features: false       # add the gaze-stability features (camera-frame gaze per frame: <name>.gaze.csv; docs/nod.md "Gaze as a nod feature"; off: not measured better)
augment:                   # training-data augmentation (nodgaze.nod.augment; beyond the thesis); copies 0 = off
  copies: 0                #   augmented copies of every training sequence
  time_warp: [0.8, 1.25]   #   replay slower/faster by a factor drawn from this range
  amp_scale: [0.7, 1.4]    #   rotation excursions about the mean orientation scaled by this factor
  axis_jitter_deg: 10.0    #   head frame tilted by a random rotation of up to this angle
decoder_grid:              # nod_crossgen: decoder values tried on the held-out settings
  smooth: [1, 5, 9, 15]
  threshold_on: [-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5]
  threshold_off: [-1.5, -1.0, -0.5, -0.25, 0.0]
decoder_overlaps: [0.1]    # nod_crossgen: decoder chosen by the mean event F over these overlaps (0.1 = the thesis's F)
thresholds: [0.1, 0.25, 0.5]   # event-matching overlap F thresholds (eq. 4.12); 0.1 is the thesis's
viewpoint_angles: [10.0, 20.0, 30.0]   # simulated camera change (Fig. 4.12)
viewpoint_axes: [pitch, roll]
holdout_settings: [conversation, fast_small, slow_large, side_view, busy, noisy, fps15, fps60, tracker_mix, tracker_real, val_mix]   # nod_crossgen
person_folds: 4            # nod_crossgen: person-held-out folds beside the setting-held-out ones
learned: []                # nod_crossgen: learned contrasts under the same protocols: [cnn] (nodgaze.nod.temporal)
shake: true                # nod / shake / none detector (beyond the thesis)
online: true               # causal detector + latency (beyond the thesis)
save_model: true           # <run dir>/nod_model.skops
plots: true
fold: null                 # nod_loso: only this leave-one-person-out fold (persons sorted); -m nod.fold=0,1,... hydra/launcher=joblib runs the folds in parallel (docs/scaling.md)
