# @package _global_
# python train.py -m experiment=clgm_eyediap_ft data.root=/path/to/EYEDIAP data.fold="range(16)"  — CLGM + MTL on Eyediap FT (thesis §5.8.2, Fig. 5.6b)
# person-independent: train on SP-FT of all subjects but one, test on its SP-FT and MP-FT (SP->SP, SP->MP); blurred synthetic eyes (§5.7.2)
# table: python -m nodgaze.core.aggregate outputs/clgm_eyediap_ft/multiruns/<stamp>; contrasts: {crtclgm,mtl,mpiigaze}_eyediap_ft
defaults:
  - override /data: eyediap
  - override /model: clgm
  - override /pretrain: synthetic
task_name: clgm_eyediap_ft
tags: [clgm, eyediap, ft]
requires:
  name: Eyediap
  layout: "<root>/Data/1_A_FT_S/{rgb_vga.mov, rgb_vga_calibration.txt, head_pose.txt, eye_tracking.txt, screen_coordinates.txt or ball_tracking.txt}, one folder per session P_C_T_H"
  command: python train.py experiment=${task_name} data.root=/path/to/EYEDIAP data.fold=0
  instead: python train.py experiment=clgm_synthetic
data:
  target: FT
  mix: true
  refine: blur
  synthetic:   # FT: the larger gaze and head ranges of the floating target (§5.7.1)
    gaze_range_deg: [45.0, 50.0]
    head_range_deg: [30.0, 40.0]
trainer:
  max_epochs: 10
pretrain:
  epochs: 3
