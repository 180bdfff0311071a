# @package _global_
# python train.py experiment=mpiigaze_utmultiview data.root=/path/to/UTMultiview data.fold=0  — MPIIGaze net contrast (Zhang et al. 2015, thesis §5.7.3) on UTMultiview (3-fold: -m data.fold=0,1,2)
defaults:
  - clgm_utmultiview
  - override /model: mpiigaze
task_name: mpiigaze_utmultiview
tags: [mpiigaze, utmultiview]
