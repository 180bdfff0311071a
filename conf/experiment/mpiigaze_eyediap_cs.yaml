# @package _global_
# python train.py experiment=mpiigaze_eyediap_cs data.root=/path/to/EYEDIAP data.fold=0  — MPIIGaze net contrast (Zhang et al. 2015, thesis §5.7.3) on Eyediap CS, leave-one-person-out (-m data.fold="range(16)")
defaults:
  - clgm_eyediap_cs
  - override /model: mpiigaze
task_name: mpiigaze_eyediap_cs
tags: [mpiigaze, eyediap_cs]
