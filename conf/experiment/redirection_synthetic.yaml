# @package _global_
# python evaluate.py experiment=redirection_synthetic hydra.run.dir=D  — the gaze redirection net trained on aligned synthetic pairs with eq. 6.4 (thesis §6.4.1-6.4.2): D/metrics.json (val L1 of image and segmentation vs redirecting nothing), D/redirection_grid_synthetic.png, TensorBoard grids and warp fields
defaults:
  - /adaptation: default
  - /redirection: default
  - override /task: redirection
  - override /callbacks: none
task_name: redirection_synthetic
tags: [redirection, synthetic]
model: null
redirection:
  domain_adaptation:
    enabled: false
