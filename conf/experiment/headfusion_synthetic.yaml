# @package _global_
# python evaluate.py experiment=headfusion_synthetic  — HeadFusion on the embedded synthetic RGB-D sequences (thesis §3.6-3.7, Tab. 3.2/3.3 columns; docs/headpose.md)
# variants (Tab. 3.2/3.3): python evaluate.py -m experiment=headfusion_synthetic headpose.variant=mean_shape,3dmm,fhm,headfusion && python -m nodgaze.headpose.report <sweep_dir>
# eta (Tab. 3.5/3.6):       python evaluate.py -m experiment=headfusion_synthetic headpose.eta=0.5,1.0,1.5 && python -m nodgaze.headpose.report <sweep_dir> --by eta --reference 1.5
defaults:
  - /headpose: default
  - override /task: headfusion
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: rgbd_synthetic
task_name: headfusion_synthetic
tags: [headpose, synthetic]
