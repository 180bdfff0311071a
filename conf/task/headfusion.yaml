# HeadFusion tracking + §3.6.3 evaluation of the sequences of cfg.data (nodgaze.headpose.tasks.track_sequences);
# the detector is headpose.detector (auto | dlib | oracle)
name: headfusion
fn: nodgaze.headpose.tasks.track_sequences
flush_every: 25         # <seq>.pose.csv is appended and flushed every N frames (never rewritten), so a failure keeps the frames done
video: true             # <seq>_overlay.mp4 (mp4v)
video_every: 1
