# Few-shot person-specific adaptation protocol (thesis §6.5-6.6; docs/adaptation.md)
ns: [1, 5, 9]            # reference samples per person
rounds: 10               # random draws of references per person (errors averaged)
t: 10                    # redirected samples per reference (RedFTAdap)
seed: 0
methods: [linadap, svradap, ftadap, diffnet, redftadap, redftadap_noda]
protocol_split: test     # test | val (the validation subjects: what hparams_search=adaptation_lr minimises)
reuse_components: true   # reuse a trained estimator / redirection net / DA / DiffNet / selection of the same config,
                         # seed, data and code (docs/adaptation.md "Reusing trained components"); false: train all
components_dir: ${paths.cache_dir}/components   # the store of reusable components
t_curve: null            # e.g. [0, 5, 10, 25, 50, 100]: RedFTAdap at n = max(ns) for each t (Fig. 6.6)
dg:                      # redirection angles (thesis §6.6.4), degrees
  mode: continuous       # continuous (MPIIGaze-like labels) | discrete (ColumbiaGaze-like)
  pitch_deg: [-10.0, 10.0]
  yaw_deg: [-15.0, 15.0]
  steps_deg: [-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0]   # discrete mode only
ftadap:                  # full-batch gradient descent (also RedFTAdap's)
  epochs: 10
  lr: 0.01               # used as it is when lr_select is null
  momentum: 0.0          # plain gradient descent, as in the thesis (0.9 was the earlier default)
  lr_select: [0.3, 0.1, 0.03, 0.01, 0.003, 0.001]   # chosen by FTAdap at n = max(ns) on the validation subjects
  lr_extend: 3           # while the best rate is at an end of the grid, extend past it (at most this often)
  select_rounds: 3
redftadap:
  epochs_mixed: 5        # originals + t*n redirected
  epochs_original: 5     # then originals only
  lr_select: ${adaptation.ftadap.lr_select}   # RedFTAdap's own rate on the validation subjects; null: FTAdap's
linadap:
  ridge: 1.0e-4
svradap:
  C: 1.0                 # used where C_select is null
  gamma_factor: 1.0      # x scikit-learn's gamma="scale"
  epsilon: 0.01          # radians
  C_select: [0.1, 1.0, 10.0, 100.0, 1000.0]      # chosen per n on the validation subjects (with gamma_factor_select)
  gamma_factor_select: [0.01, 0.1, 1.0, 10.0]
  gamma_extend: 2        # a best gamma factor at an end of the grid: extend by a decade past it (at most this often)
diffnet:
  num_pairs: 6000        # same-subject training pairs
  val_pairs: 1000
  epochs: 3
  lr: 1.0e-3
  batch_size: 64
  hidden: 256
