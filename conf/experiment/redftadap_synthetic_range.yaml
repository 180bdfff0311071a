# @package _global_
# python evaluate.py -m experiment=redftadap_synthetic_range "adaptation.dg.pitch_deg=[-5,5],[-10,10]" "adaptation.dg.yaw_deg=[-5,5],[-10,10],[-15,15]"  — ablation: redirection ranges (thesis §6.7.3, Tab. 6.3/6.4), RedFTAdap at n = 9; python -m nodgaze.core.aggregate outputs/redftadap_synthetic_range/multiruns/<stamp>
# discrete angles (ColumbiaGaze-like): add adaptation.dg.mode=discrete
defaults:
  - redftadap_synthetic
  - _self_
task_name: redftadap_synthetic_range
adaptation:
  methods: [redftadap]
  ns: [9]
