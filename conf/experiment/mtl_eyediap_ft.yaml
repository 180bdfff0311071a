# @package _global_
# python train.py experiment=mtl_eyediap_ft data.root=/path/to/EYEDIAP data.fold=0  — MTL contrast (thesis §5.7.3, Fig. 5.5a) on Eyediap FT, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_ft
  - override /model: mtl
task_name: mtl_eyediap_ft
tags: [mtl, eyediap_ft]
