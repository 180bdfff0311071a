# @package _global_
# python evaluate.py -m experiment=redftadap_synthetic hparams_search=adaptation_lr — Optuna (TPE) over the few-shot
# adaptation learning rates (thesis §6.6: FTAdap / RedFTAdap fine-tuning, the redirection net's domain adaptation),
# minimising the adapted gaze error at n = max(adaptation.ns) on the VALIDATION subjects (adaptation.protocol_split=val:
# the test subjects are never seen by the search). The best values: <multirun dir>/optimization_results.yaml; then
# run the experiment with them on the test subjects. quick: ... hydra.sweeper.n_trials=4 adaptation.rounds=2
defaults:
  - override /hydra/sweeper: optuna
optimized_metric: val/adapted_error_deg
adaptation:
  protocol_split: val
  methods: [ftadap, redftadap]
  ftadap:
    lr_select: null   # the search chooses the rate (lr_select would re-choose it on the same subjects)
hydra:
  sweeper:
    study_name: adaptation_lr
    direction: minimize
    n_trials: 16
    n_jobs: 1
    max_failure_rate: 0.5   # a trial that yields no metric (every frame lost) is dropped, the search goes on
    storage: null
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: 1234
      n_startup_trials: 5
    params:
      adaptation.ftadap.lr: tag(log, interval(1e-4, 3e-2))
      redirection.domain_adaptation.lr: tag(log, interval(1e-4, 1e-2))
