# HeadFusion tracker settings (thesis chapter 3), group `headpose`: experiments include it with
# `- /headpose: default` and read it as cfg.headpose; nodgaze.headpose.tracker.build_tracker(cfg.headpose, ...)
# builds the tracker. Schema and every default: nodgaze.headpose.tracker.TrackerConfig and its sections
# (ModelConfig, ICPConfig, KLTConfig, FittingConfig, TSDFConfig, ScheduleConfig), each key documented
# there with "thesis" (value stated in the thesis) or "ours"; docs/headfusion_tracker.md lists them.
# Override any key: headpose.variant=no_klt headpose.eta=0.5 headpose.icp.max_iterations=20
# headpose.detector=dlib|oracle|given: dlib by default on every source (no face -> frame not initialised, retried
# on the next frame; never a silent switch to ground truth); oracle = ground-truth landmarks + oracle_noise_px
# (synthetic only), given = a folder's landmarks_2d.npy as they are — both only when named here
# (nodgaze.headpose.init). The headfusion_* experiments set headpose.seed: ${seed} (KLT features, sample choices).
defaults:
  - tracker_schema
  - _self_
