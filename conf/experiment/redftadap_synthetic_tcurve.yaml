# @package _global_
# python evaluate.py experiment=redftadap_synthetic_tcurve hydra.run.dir=D  — RedFTAdap error against t (thesis §6.7.4, Fig. 6.6) at n = 9 on paired reference draws, one run (D/t_curve.png, redftadap_t<t>_n9_deg)
defaults:
  - redftadap_synthetic
  - _self_
task_name: redftadap_synthetic_tcurve
adaptation:
  methods: [ftadap, redftadap]
  ns: [9]
  t_curve: [0, 5, 10, 25, 50, 100]
