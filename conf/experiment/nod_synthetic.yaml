# @package _global_
# python evaluate.py experiment=nod_synthetic  — nod/shake detection, leave-one-person-out on the embedded synthetic conversations (thesis §4.6.1, Tab. 4.2, Fig. 4.10-4.13)
# m sweep (Tab. 4.2 / Fig. 4.10): python evaluate.py -m experiment=nod_synthetic nod.m=1,3,5,7 && python -m nodgaze.nod.report <sweep_dir>
# full size (about 20x the default; tens of minutes on 2 cores): python evaluate.py experiment=nod_synthetic nod.generator.n_persons=12 nod.generator.duration_s=600 nod.max_pos=4000 'nod.grid.linear.C=[0.001,0.01,0.1,1.0]' 'nod.grid.rbf.C=[0.1,1.0,10.0,100.0]' 'nod.grid.rbf.gamma=[0.001,0.005,0.02,0.05]'
defaults:
  - /nod: synthetic
  - override /data: pose_sequences
  - override /model: null
  - override /trainer: null
  - override /task: nod_loso
task_name: nod_synthetic
tags: [nod, synthetic]
