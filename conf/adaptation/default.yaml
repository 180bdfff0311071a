# Few-shot person-specific adaptation protocol (thesis §6.5-6.6; docs/adaptation.md). Schema, every default and
# every range: nodgaze.adaptation.config.AdaptationConfig (this file is a diff of it; `--cfg job` shows the values).
# ns                 reference samples per person
# rounds             random draws of references per person (errors averaged)
# t                  redirected samples per reference (RedFTAdap)
# seed, methods      the protocol's seed; among linadap, svradap, ftadap, diffnet, redftadap, redftadap_noda
# protocol_split     test | val (the validation subjects: what hparams_search=adaptation_lr minimises)
# reuse_components   reuse a trained estimator / redirection net / DA / DiffNet / selection of the same config,
#                    seed, data and code (docs/adaptation.md "Reusing trained components"); false: train all
# components_dir     the store of reusable components (<paths.cache_dir>/components)
# t_curve            e.g. [0, 5, 10, 25, 50, 100]: RedFTAdap at n = max(ns) for each t (Fig. 6.6); null: none
# dg                 redirection angles (thesis §6.6.4), degrees: mode continuous (MPIIGaze-like labels) | discrete
#                    (ColumbiaGaze-like); pitch_deg, yaw_deg (continuous ranges); steps_deg (discrete mode only)
# ftadap             full-batch gradient descent (also RedFTAdap's): epochs; lr (used as it is when lr_select is
#                    null); momentum (0: plain gradient descent, as in the thesis; 0.9 was the earlier default);
#                    lr_select (chosen by FTAdap at n = max(ns) on the validation subjects); lr_extend (while the
#                    best rate is at an end of the grid, extend past it, at most this often); select_rounds
# redftadap          epochs_mixed (originals + t*n redirected), epochs_original (then originals only), lr_select
#                    (RedFTAdap's own rate on the validation subjects, default FTAdap's grid; null: FTAdap's rate)
# linadap            ridge
# svradap            C (used where C_select is null); gamma_factor (x scikit-learn's gamma="scale"); epsilon
#                    (radians); C_select, gamma_factor_select (chosen per n on the validation subjects); gamma_extend
#                    (a best gamma factor at an end of the grid: extend by a decade past it, at most this often)
# diffnet            num_pairs (same-subject training pairs), val_pairs, epochs, lr, batch_size, hidden
defaults:
  - adaptation_schema
  - _self_
