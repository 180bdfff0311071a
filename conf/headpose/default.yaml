# HeadFusion tracker settings (thesis chapter 3), group `headpose`: experiments include it with
# `- /headpose: default` and read it as cfg.headpose; nodgaze.headpose.tracker.build_tracker(cfg.headpose, ...)
# builds the tracker. Schema and every default: nodgaze.headpose.tracker.TrackerConfig and its sections
# (ModelConfig, ICPConfig, KLTConfig, FittingConfig, TSDFConfig, ScheduleConfig), each key documented
# there with "thesis" (value stated in the thesis) or "ours"; docs/headfusion_tracker.md lists them.
# Override any key: headpose.variant=no_klt headpose.eta=0.5 headpose.icp.max_iterations=20
# headpose.detector=auto|dlib|oracle (auto: the oracle where frames carry ground-truth landmarks, else dlib).
defaults:
  - tracker_schema
  - _self_
