# @package _global_
# python train.py experiment=mpiigaze_eyediap_ft data.root=/path/to/EYEDIAP data.fold=0  — MPIIGaze net contrast (Zhang et al. 2015, thesis §5.7.3) on Eyediap FT, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_ft
  - override /model: mpiigaze
task_name: mpiigaze_eyediap_ft
tags: [mpiigaze, eyediap_ft]
