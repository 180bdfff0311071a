# @package _global_
# python evaluate.py experiment=redftadap_synthetic_noda hydra.run.dir=D  — ablation: RedFTAdap with the redirection net trained on synthetic pairs only, no domain adaptation (thesis §6.7.5, Tab. 6.5/6.6); the default run already reports redftadap_noda_n<n>_deg on paired draws
defaults:
  - redftadap_synthetic
  - _self_
task_name: redftadap_synthetic_noda
redirection:
  domain_adaptation:
    enabled: false
adaptation:
  methods: [ftadap, redftadap]
