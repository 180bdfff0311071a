# @package _global_
# python train.py experiment=crtclgm_eyediap_cs data.root=/path/to/EYEDIAP data.fold=0  — CrtCLGM + MTL (corrected CLGM, thesis §5.6.3) on Eyediap CS, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_cs
task_name: crtclgm_eyediap_cs
tags: [crtclgm, eyediap_cs]
pretrain:
  correct: true
