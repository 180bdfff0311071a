# HeadFusion tracker settings (thesis chapter 3), group `headpose`: experiments include it with
# `- /headpose: default` in their defaults (or `- override /headpose: default`) and read it as cfg.headpose;
# nodgaze.headpose.tracker.build_tracker(cfg.headpose, cfg.paths.shared_dir) builds the tracker.
# "thesis" = value stated in the thesis; "ours" = the thesis gives none (or it follows from our substitutes).

# System preset (§3.6.5, Tab. 3.2-3.6), resolved in Python (nodgaze.headpose.variants) to the flags below:
#   mean_shape | 3dmm | sfm_id | sfm_exp | fhm | headfusion |
#   no_correction | no_klt | no_sym | no_fitting | no_klt_lap_sym
variant: headfusion

# Component flags: null = take the variant's value; true/false overrides it (e.g. variant=headfusion use_klt=false).
use_fitting: null         # online multi-instance 3DMM fitting (§3.5.1)
use_laplacian: null       # 50 Laplacian eigenvector bases in the fit (eq. 3.6)
use_symmetry: null        # symmetry regulariser (eq. 3.9)
use_expressions: null     # SFM expression blendshapes in the fit (SFM-EXP, stands in for FWH-EXP)
use_reconstruction: null  # TSDF head reconstruction in the head model (§3.5.2-3.5.3)
use_correction: null      # pose bias correction between reconstruction and 3DMM (§3.5.4)
use_klt: null             # KLT coarse temporal alignment (eq. 3.2-3.3)
fhm: null                 # head model from the reconstruction only after schedule.fhm_init_frames (FHM)

eta: 1.5                  # N_r / N_m, reconstruction samples per 3DMM vertex in the head model (thesis 1.5; sweep 0.5/1.0/1.5)
c: 1.0                    # stiffness factor on gamma_1..3 (thesis sweep 0.001 .. 1000, §3.7.3)
seed: 0                   # random feature/sample choices
fitting_synchronous: false  # true: fit in the tracking thread (reproducible; the thesis runs it in a separate thread)
blas_threads: 1           # BLAS threads while a tracker lives (null = leave as is); small matrices, threads only spin (ours)

detector: dlib            # landmark detector for (re)initialisation: dlib (§3.4.2) | oracle (synthetic landmarks + noise)
oracle_noise_px: 2.0      # oracle detector's Gaussian pixel noise (ours)
dlib_upsample: 1          # dlib detector upsampling passes (ours)

model:                    # 3DMM (SFM stands in for the BFM)
  n_shape: 50             # N_b identity bases (thesis 50)
  n_laplacian: 50         # N_l Laplacian bases (thesis 50)
  laplacian_scale_mm: 1.0 # lambda_l: RMS vertex displacement of beta = 1 (ours)
  n_subset: 1000          # N_m, 3DMM vertices in the head model, denser on rigid regions (ours)

icp:                      # point-to-plane ICP (§3.4.1, eq. 3.1)
  max_iterations: 10      # Gauss-Newton iterations per frame (ours)
  d_full_mm: 10.0         # weight 1 below 1 cm (thesis)
  d_max_mm: 40.0          # weight 0 beyond 4 cm (thesis)
  r2_mm: 5.0              # r1 / (d - r2)^2 decay, r1 = (d_full - r2)^2 for continuity (ours)
  max_normal_angle_deg: 45.0  # weight 0 if normals differ more (thesis)
  shooting_steps: 2       # normal-shooting refinements of the projective correspondence (ours)
  tol_rad: 5.0e-4         # convergence: rotation update, rad (ours; the pixel-grid floor is ~0.02°)
  tol_mm: 5.0e-2          # convergence: translation update (ours)
  min_valid: 12           # fewest weighted correspondences to update the pose (ours)
  failure_ratio: 0.01     # eq. 3.4: lost if sum of visible weights < 0.01 x visible count (thesis)

klt:                      # KLT coarse alignment (eq. 3.2-3.3)
  n_landmarks: 70         # landmark features (thesis 70; 49 iBUG-mapped SFM vertices + nearest vertices)
  n_random: 80            # random head-model features (thesis 80)
  win_size: 11            # LK window, px (ours)
  max_level: 3            # LK pyramid levels (ours)
  fb_max_px: 2.0          # forward-backward error cut, px (ours)
  fb_sigma_px: 1.0        # confidence exp(-(fb/sigma)^2) (ours)
  max_depth_jump_mm: 80.0 # drop a feature whose lifted depth jumps more (ours)
  gamma: 20000.0          # rotation regulariser gamma ||R - I||^2, mm^2 (ours)
  iterations: 6           # Gauss-Newton iterations (ours)
  min_features: 8         # fewer surviving features -> keep the previous pose (ours)

fitting:                  # multi-instance 3DMM fitting (eq. 3.7-3.9)
  gamma1: 100.0           # identity stiffness (ours)
  gamma2: 100.0           # Laplacian stiffness (ours)
  gamma3: 5.0             # symmetry stiffness (ours)
  gamma_exp: 100.0        # expression stiffness, SFM-EXP (ours)
  schedule: [16.0, 8.0, 4.0, 2.0, 1.0, 1.0]  # stiffness multipliers along Gauss-Newton iterations (Amberg et al.; ours)
  pose_iterations: 3      # rigid ICP iterations per sample per Gauss-Newton iteration (ours)
  neighbourhood_deg: 8.0  # a frame this close to an empty predefined pose (Fig. 3.4) joins the sample set (ours)
  min_fitness_ratio: 0.5  # ... if its mean ICP weight is at least this (ours)

tsdf:                     # head reconstruction (§3.5.2, eq. 3.10-3.13); axes (x width, y height, z depth), head frame
  size_mm: [190.0, 280.0, 280.0]      # 19 x 28 x 28 cm (thesis)
  resolution: [128, 128, 128]         # steps per axis (thesis)
  origin_mm: [-95.0, -130.0, -250.0]  # lower corner; SFM origin is near the nose tip (ours)
  tau_mm: 10.0            # TSDF truncation thickness tau (ours)
  min_weight: 25.0        # marching cubes on voxels observed > 25 times (thesis)

schedule:
  fuse_all_until: 300     # fuse every frame for the first 300 frames (thesis)
  fuse_every: 5           # then every 5th frame (thesis)
  correction_every: 100   # pose bias correction period, frames (thesis)
  correction_max_deg: 10.0  # reject larger correction updates as failed registrations (ours)
  correction_max_mm: 30.0   # (ours)
  fhm_init_frames: 25     # FHM: 3DMM used during the first 25 frames (thesis)
  init_min_points: 6      # landmark pairs needed for the initial rigid fit (ours)
