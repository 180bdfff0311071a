# The Constrained Landmark-Gaze Model artefact (thesis §5.5, §5.7.2): PCA of [y_1..y_17, x_1..x_17, pitch, yaw]
# from frontal UnityEyes-format samples in the setting's gaze range; cached under data/cache/clgm/ by this config.
# source: renderer (our UnityEyes-style renderer) | unityeyes (a UnityEyes folder: clgm.root=PATH of N.jpg + N.json)
_target_: nodgaze.gaze.clgm.load_or_build
source: renderer
root: null
path: null            # an explicit artefact file (.npz); checked against the settings below
num_samples: 5000
# max |pitch|, |yaw| eye-in-head of the setting (§5.7.2): that of the auxiliary synthetic eyes, else 30/40
gaze_range_deg: ${oc.select:data.synthetic.gaze_range_deg,[30.0, 40.0]}
frontal_tol_deg: 5.0  # unityeyes source: max |head pitch|, |yaw| of a "frontal" sample
n_components: null    # null: all 36 (eq. 5.3)
height: 36
width: 60
eye_width_frac: 0.5
seed: 0
cache_dir: ${paths.cache_dir}
