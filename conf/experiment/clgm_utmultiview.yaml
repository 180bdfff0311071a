# @package _global_
# python train.py -m experiment=clgm_utmultiview data.root=/path/to/UTMultiview data.fold=0,1,2  — CLGM + MTL on UTMultiview (thesis §5.8.1, Fig. 5.6a)
# 3-fold by subject; train: real 'synth' views of the training subjects + histogram-equalised synthetic eyes (§5.7.2); test: real 'test' images
# table: python -m nodgaze.core.aggregate outputs/clgm_utmultiview/multiruns/<stamp>; contrasts: {crtclgm,mtl,mpiigaze,baseline}_utmultiview
defaults:
  - override /data: utmultiview
  - override /model: clgm
  - override /pretrain: synthetic
task_name: clgm_utmultiview
tags: [clgm, utmultiview]
requires:
  name: UTMultiview
  layout: "<root>/s00/{test,synth}/000_left.csv, 000_left.zip, 000_right.csv, 000_right.zip ... s49/ (csv rows: gaze xyz, head rotation vector, translation; zip: 00000000.bmp ... in row order)"
  command: python train.py experiment=${task_name} data.root=/path/to/UTMultiview data.fold=0
  instead: python train.py experiment=clgm_synthetic
data:
  mix: true
  refine: histeq
trainer:
  max_epochs: 10
pretrain:
  epochs: 3
