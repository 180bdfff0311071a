# Cross-generator validation (nod_crossgen): one generator setting held out at a time, 4 persons x 90 s each.
defaults:
  - synthetic
  - _self_
generator:
  n_persons: 4
  duration_s: 90.0
  noise: null              # each setting's own tracker noise
viewpoint_angles: []       # relative features are viewpoint-invariant; the side_view setting tests the camera
cv: 3                      # CPU size: 3-fold CV for the grid search (8 settings x 8 detectors per fold)
max_pos: 1500
person_folds: 2
primary_kernel: linear     # the shake folds use the kernel that is shipped (linear carries over better, docs/nod.md)
online: false              # the online twin is evaluated after selection, with the selected features and kernel
positives: all             # subtle nods/shakes are training positives too: selected on the held-out settings (docs/nod.md)
kernels: [linear]          # CPU size: RBF carried over worse for every feature set (docs/nod.md); add nod.kernels=[linear,rbf] to compare
decoder_overlaps: [0.1, 0.25, 0.5]   # the decoder must also cover its nods (overlap 0.1 alone chose stretches of seconds)
learned: [cnn]             # the temporal CNN is a candidate beside the SVMs, offline and online (it is what ships, docs/nod.md)
