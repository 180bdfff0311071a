# HeadFusion tracking + §3.6.3 evaluation of the sequences of cfg.data (nodgaze.headpose.tasks.headfusion)
name: headfusion
fn: nodgaze.headpose.tasks.headfusion
detector: auto          # auto: oracle landmarks (+ noise) where frames carry GT landmarks (synthetic), else headpose.detector (dlib)
oracle_noise_px: 2.0    # pixel noise of the oracle landmark detector
flush_every: 25         # <seq>.pose.csv is rewritten every N frames, so a failure keeps the frames done
video: true             # <seq>_overlay.mp4 (mp4v)
video_every: 1
