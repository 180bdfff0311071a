# @package _global_
# python train.py experiment=mtl_utmultiview data.root=/path/to/UTMultiview data.fold=0  — MTL contrast (thesis §5.7.3, Fig. 5.5a) on UTMultiview (3-fold: -m data.fold=0,1,2)
defaults:
  - clgm_utmultiview
  - override /model: mtl
task_name: mtl_utmultiview
tags: [mtl, utmultiview]
