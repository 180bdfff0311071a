# @package _global_
# python train.py experiment=mtl_eyediap_cs data.root=/path/to/EYEDIAP data.fold=0  — MTL contrast (thesis §5.7.3, Fig. 5.5a) on Eyediap CS, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_cs
  - override /model: mtl
task_name: mtl_eyediap_cs
tags: [mtl, eyediap_cs]
