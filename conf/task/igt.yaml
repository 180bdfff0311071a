# IGT evaluation (thesis §3.6.4, Tab. 3.1): pose from <= 6 annotated landmarks + depth vs ground truth
# Schema and defaults: nodgaze.headpose.tasks.IgtTaskConfig:
# annotation_noise_px   noise added to projected GT landmarks (synthetic); real data use dlib's landmarks
# every                 every N-th frame with ground truth
# min_points            fewest annotated landmarks with depth for an IGT pose
# max_rmse_mm           reject fits with a larger RMS residual (stand-in for the thesis's visual validation)
defaults:
  - igt_schema
  - _self_
name: igt
fn: nodgaze.headpose.tasks.evaluate_igt
