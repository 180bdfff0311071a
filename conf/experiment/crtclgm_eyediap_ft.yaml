# @package _global_
# python train.py experiment=crtclgm_eyediap_ft data.root=/path/to/EYEDIAP data.fold=0  — CrtCLGM + MTL (corrected CLGM, thesis §5.6.3) on Eyediap FT, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_ft
task_name: crtclgm_eyediap_ft
tags: [crtclgm, eyediap_ft]
pretrain:
  correct: true
