# Gaze redirection net (thesis §6.4.2, App. A2) pre-trained on aligned synthetic pairs (§6.4.1, eq. 6.4),
# then adapted to the real data of cfg.data (§6.4.3). CPU sizes; the thesis: 3K groups x 10 gazes, 10K pairs.
# Schema and the defaults of the own keys: nodgaze.redirection.config.RedirectionConfig (this file is a diff of it;
# `--cfg job` shows the values); net, data and optimizer are _target_ nodes, their values below.
# seg_weight          the segmentation loss's weight (eq. 6.4)
# epochs              pre-training epochs on the synthetic pairs
# init                a run's redirection_net.pt to start from (epochs: 0 uses it as it is); null: none
# achieved_pairs      held-out (test-subject) images on which the achieved redirection is measured
# domain_adaptation   enabled; epochs; lr (0.01 pushed the net towards the identity: cycle loss down, gaze loss up,
#                     docs/RESULTS.md); momentum; batch_size; cycle_params (all | deep: which image-encoder
#                     parameters the cycle loss steps; all collapsed to the identity, docs/adaptation.md);
#                     cycle_every (one cycle step per this many gaze steps; 1: strict alternation, §6.4.3);
#                     gaze_lr (the gaze step's SGD rate; null: lr; 0.001 and 0.01 left the gaze loss flat);
#                     select_epoch (keep the DA epoch >= 1 of the lowest gaze loss on fixed validation-subject
#                     pairs; false: the last); epochs 4 (2, the quick size's 1, moved the gaze loss less than its
#                     noise: docs/adaptation.md)
defaults:
  - redirection_schema
  - _self_
net:
  _target_: nodgaze.redirection.net.RedirectionNet
  in_channels: 1
  channels: 8
  cond_features: 16
  padding: border        # border | zeros (zeros is eq. 6.2 literally)
data:
  _target_: nodgaze.redirection.data.RedirectionDataModule
  source:
    _target_: nodgaze.redirection.data.render_groups
    _partial_: true
    num_groups: 300
    group_size: 10
    domain: synthetic
    refine: none         # none | histeq (MPIIGaze, thesis §6.7.5) | blur
    height: 36
    width: 60
    gaze_range_deg: [25.0, 35.0]
    head_range_deg: [20.0, 30.0]
    seed: 1
    cache_dir: ${paths.cache_dir}/synth_eyes
  num_pairs: 4000
  val_pairs: 512
  val_groups: 30
  batch_size: 64
  seed: 0
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 1.0e-3
