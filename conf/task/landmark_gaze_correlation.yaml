# Correlation of eye landmarks and gaze on the eye set of cfg.eyes (thesis §5.3, Fig. 5.1).
# Schema and defaults: nodgaze.synth.eyeimages.tasks.LandmarkGazeTaskConfig:
# align   global eye centre: eyeball (fixed image point) | lid_center (per-sample lid mean)
defaults:
  - landmark_gaze_correlation_schema
  - _self_
name: landmark_gaze_correlation
fn: nodgaze.synth.eyeimages.tasks.correlate_landmarks_gaze
