# @package _global_
# python train.py experiment=clgm_analysis  — the analysis gaze model (docs/analysis.md): the shipped CLGM + MTL
# (clgm_synthetic.pt) fine-tuned on eye crops made as the analysis (analyze.py) makes them (data=analysis_eyes:
# 96 renderer persons x 160 eyes composited at 400-900 mm, tracking errors; 84 train / 4 val / 8 test persons)
defaults:
  - override /data: analysis_eyes
  - override /model: clgm_finetune
  - override /clgm: null       # the CLGM artefact comes with the checkpoint (model.net.path)
task_name: clgm_analysis
tags: [clgm, analysis]
trainer:
  max_epochs: 8
