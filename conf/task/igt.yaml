# IGT evaluation (thesis §3.6.4, Tab. 3.1): pose from <= 6 annotated landmarks + depth vs ground truth
name: igt
fn: nodgaze.headpose.tasks.evaluate_igt
annotation_noise_px: 1.5   # noise added to projected GT landmarks (synthetic); real data use dlib's landmarks
every: 5                   # every N-th frame with ground truth
min_points: 3              # fewest annotated landmarks with depth for an IGT pose
max_rmse_mm: 10.0          # reject fits with a larger RMS residual (stand-in for the thesis's visual validation)
