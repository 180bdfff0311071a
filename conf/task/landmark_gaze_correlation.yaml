# Correlation of eye landmarks and gaze on nodgaze.synth.eyes samples (thesis §5.3, Fig. 5.1).
name: landmark_gaze_correlation
fn: nodgaze.synth.eyes.correlation.run
