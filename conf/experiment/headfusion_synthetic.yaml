# @package _global_
# python evaluate.py experiment=headfusion_synthetic  — HeadFusion on the embedded synthetic RGB-D sequences (thesis §3.6-3.7, Tab. 3.2/3.3 columns; docs/headpose.md)
# out-of-model identities + the BIWI scanned head (data.identity=in_model: the old exact-SFM faces); dlib initialisation
# (headpose.detector=oracle: ground-truth landmarks + 2 px noise, explicit only)
# variants (Tab. 3.2/3.3): python evaluate.py -m experiment=headfusion_synthetic headpose.variant=mean_shape,3dmm,fhm,headfusion seed=0,1,2 && python -m nodgaze.headpose.report <sweep_dir>
# ablations (Tab. 3.5/3.6): ... headpose.variant=no_correction,no_klt,no_sym,no_fitting,no_klt_lap_sym seed=0,1,2; stiffness: headpose.c=0.01,100
# eta (Tab. 3.5/3.6):       python evaluate.py -m experiment=headfusion_synthetic headpose.eta=0.5,1.0,1.5 && python -m nodgaze.headpose.report <sweep_dir> --by eta --reference 1.5
defaults:
  - /headpose: default
  - override /task: headfusion
  - override /model: null
  - override /trainer: null
  - override /callbacks: null
  - override /logger: null
  - override /data: rgbd_synthetic
headpose:
  seed: ${seed}  # the run's seed: KLT features, sample choices (the oracle's noise too)
task_name: headfusion_synthetic
tags: [headpose, synthetic]
