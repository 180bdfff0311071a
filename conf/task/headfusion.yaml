# HeadFusion tracking + §3.6.3 evaluation of the sequences of cfg.data (nodgaze.headpose.tasks.track_sequences);
# the detector is headpose.detector (auto | dlib | oracle)
# Schema and defaults: nodgaze.headpose.tasks.HeadFusionTaskConfig:
# flush_every   <seq>.pose.csv is appended and flushed every N frames (never rewritten), so a failure keeps the frames done
# video         <seq>_overlay.mp4 (mp4v); video_every: every N-th frame in it
defaults:
  - headfusion_schema
  - _self_
name: headfusion
fn: nodgaze.headpose.tasks.track_sequences
