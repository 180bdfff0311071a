# The embedded synthetic RGB-D head sequences (nodgaze.synth.rgbd; SFM identity + expression, skull and
# hair, torso, hand occlusions, speech, Kinect-like depth), generated once and cached under root.
source: synthetic
root: ${paths.cache_dir}
seed: 0
scripts: [speech, profile_back, fast]   # see nodgaze.synth.rgbd.generator.SCRIPTS
frames: 150                             # per sequence (30 fps)
width: 640
height: 480
distance_mm: 950.0
noise_scale: 1.0                        # x Kinect axial noise 1.425e-6 z^2 mm
hole_scale: 1.0                         # x hole probabilities (edges, grazing angles, hair, dropouts)
shape_std: 0.8                          # identity coefficient std (in units of the SFM eigenvalues)
sequences: null                         # null = all; or a list of folder names, e.g. [00_speech]
max_frames: null                        # trim each sequence (tests, quick looks)
