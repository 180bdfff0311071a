# @package _global_
# python evaluate.py -m experiment=headfusion_synthetic hparams_search=headfusion_eta — Optuna (TPE) over HeadFusion's
# eta (thesis §3.5.3: N_r / N_m, reconstruction samples per 3DMM vertex in the head model; thesis 1.5) minimising
# the mean pose error on a VALIDATION set of synthetic sequences: drawn with data.seed=1000 (other identities, noise and motion than the
# reported runs' seeds 0-2, which are never seen by the search). Each trial is one job of the multirun folder;
# the best value: <multirun dir>/optimization_results.yaml. quick: ... hydra.sweeper.n_trials=4 data.max_frames=60
defaults:
  - override /hydra/sweeper: optuna
optimized_metric: mean_error_deg
data:
  seed: 1000   # the validation sequences
hydra:
  sweeper:
    study_name: headfusion_eta
    direction: minimize
    n_trials: 12
    n_jobs: 1
    max_failure_rate: 0.5   # a trial that yields no metric (every frame lost) is dropped, the search goes on
    storage: null
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: 1234
      n_startup_trials: 4
    params:
      headpose.eta: interval(0.25, 3.0)
