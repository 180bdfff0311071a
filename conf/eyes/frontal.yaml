# Eye-set generation (group `eyes`; schema and defaults: nodgaze.synth.eyeimages.tasks.EyeSetConfig, every key
# documented there). `frontal`: the thesis §5.3 set of Fig. 5.1 — 50,000 random people, frontal head,
# gaze uniform in [-45°, 45°] pitch and yaw, landmarks only (no pixels).
# Quick: python evaluate.py experiment=landmark_gaze_correlation eyes.num_samples=2000
defaults:
  - eye_set_schema
  - _self_
