# @package _global_
# python train.py -m experiment=clgm_eyediap_cs data.root=/path/to/EYEDIAP data.fold="range(16)"  — CLGM + MTL on Eyediap CS (thesis §5.8.2, Fig. 5.6b)
# person-independent: train on SP-CS of all subjects but one, test on its SP-CS and MP-CS (SP->SP, SP->MP); blurred synthetic eyes (§5.7.2)
# table: python -m nodgaze.core.aggregate outputs/clgm_eyediap_cs/multiruns/<stamp>; contrasts: {crtclgm,mtl,mpiigaze}_eyediap_cs
defaults:
  - override /data: eyediap
  - override /model: clgm
  - override /pretrain: synthetic
task_name: clgm_eyediap_cs
tags: [clgm, eyediap, cs]
requires:
  name: Eyediap
  layout: "<root>/Data/1_A_CS_S/{rgb_vga.mov, rgb_vga_calibration.txt, head_pose.txt, eye_tracking.txt, screen_coordinates.txt or ball_tracking.txt}, one folder per session P_C_T_H"
  command: python train.py experiment=${task_name} data.root=/path/to/EYEDIAP data.fold=0
  instead: python train.py experiment=clgm_synthetic
data:
  target: CS
  mix: true
  refine: blur
trainer:
  max_epochs: 10
pretrain:
  epochs: 3
