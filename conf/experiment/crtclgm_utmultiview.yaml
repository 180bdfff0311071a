# @package _global_
# python train.py experiment=crtclgm_utmultiview data.root=/path/to/UTMultiview data.fold=0  — CrtCLGM + MTL (corrected CLGM, thesis §5.6.3) on UTMultiview (3-fold: -m data.fold=0,1,2)
defaults:
  - clgm_utmultiview
task_name: crtclgm_utmultiview
tags: [crtclgm, utmultiview]
pretrain:
  correct: true
