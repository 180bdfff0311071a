"""Named tracker-noise parameter sets of the conversation generator (docs/nod.md; thesis §4.5.1, §4.6.1).

Plain dictionaries of :class:`~nodgaze.synth.motion.conversation.TrackerNoise` fields, with where each
number comes from. These are generator *parameters*, not results:

- ``headfusion`` (the default): measured by :mod:`nodgaze.synth.motion.noise_fit` from our HeadFusion
  (docs/headfusion_tracker.md, thesis §3) on the embedded synthetic RGB-D benchmark (3 sequences x 150 frames, Kinect-v1
  depth noise, oracle landmarks + 2 px noise) against its ground truth. The synthetic RGB-D data are
  far easier than real recordings (rigid skull, clean geometry; docs/headpose.md), so this is the noise
  of *our tracker on our synthetic data*, probably milder than a real Kinect tracker's on UBImpressed or
  KTH-Idiap (§4.5.1: people far from the sensor and seen from the side give noisier poses, §4.6.2).
  No tracking loss was observed in those 450 frames, so the measured loss rate is 0 (95 % upper bound in
  ``PROVENANCE``); ``lost_frames`` is then unused and kept at the assumed range.
- ``headfusion_ar``: the same HeadFusion run fitted with **correlated** jitter (AR(1), lag-one correlation
  0.70 in rotation, 0.81 in translation) plus the random walk — the error is correlated over a few frames,
  which the white model cannot reproduce (it overstates lag-1 noise 1.7x); used by the ``tracker_mix`` and
  ``val_mix`` settings of the cross-generator validation (docs/nod.md, "Tracker noise").
- ``headfusion_biwi_ar``: HeadFusion on renders of a **real scanned head** (the BIWI scan ``biwi01``, a
  head outside the face model the tracker fits; docs/headpose.md "Out-of-model heads"), initialised by
  dlib, fitted with the same AR(1) + random-walk model: 11 sequences (speech, fast, profile/back and
  UbiPose-like scripts, 3 seeds), 2,268 frames within 60°. Jitter 0.27° / 0.39 mm like the synthetic
  heads', but less correlated (lag-one 0.32 / 0.34) and with more drift in translation (0.09 mm/frame);
  a larger share of its frame-to-frame power lies at 2-8 Hz (0.52 vs 0.38), where nods live. Used by
  the ``tracker_real`` setting of the cross-generator validation.
- ``assumed``: the documented assumption used before HeadFusion existed (0.25° + 1 mm white jitter,
  random-walk drift 0.02° / 0.05 mm per frame, 0.5 lost stretches per minute of 1-20 frames).
- ``noisy``: an *assumed* far/side-view tracker for the cross-generator validation (docs/nod.md): 2.4x
  the measured rotation jitter, 6x the translation jitter, the measured drift, and 2 lost stretches per
  minute of 3-30 frames — what §4.5.1 describes for people far from the sensor and seen from the side.
  Not measured (we have no real-recording tracker run).
"""

from __future__ import annotations

__all__ = ["NOISE_PRESETS", "PROVENANCE", "DEFAULT_NOISE"]

DEFAULT_NOISE = "headfusion"

NOISE_PRESETS: dict[str, dict] = {
    "assumed": {
        "rot_jitter_deg": 0.25,
        "trans_jitter_mm": 1.0,
        "rot_drift_deg": 0.02,
        "trans_drift_mm": 0.05,
        "lost_per_min": 0.5,
        "lost_frames": (1, 20),
    },
    "noisy": {                           # assumed: PROVENANCE["noisy"]
        "rot_jitter_deg": 0.5,
        "trans_jitter_mm": 2.0,
        "rot_drift_deg": 0.065,
        "trans_drift_mm": 0.08,
        "lost_per_min": 2.0,
        "lost_frames": (3, 30),
    },
    "headfusion_ar": {                   # measured: PROVENANCE["headfusion_ar"] (AR(1) jitter + random walk)
        "rot_jitter_deg": 0.2599,
        "rot_jitter_ar": 0.70,
        "trans_jitter_mm": 0.4305,
        "trans_jitter_ar": 0.81,
        "rot_drift_deg": 0.05892,
        "trans_drift_mm": 0.01327,
        "lost_per_min": 0.0,             # no loss in 450 frames (95 % upper bound 14.8 per min)
        "lost_frames": (1, 20),
    },
    "headfusion_biwi_ar": {              # measured: PROVENANCE["headfusion_biwi_ar"] (real scanned head, dlib init)
        "rot_jitter_deg": 0.2697,
        "rot_jitter_ar": 0.32,
        "trans_jitter_mm": 0.3894,
        "trans_jitter_ar": 0.34,
        "rot_drift_deg": 0.05651,
        "trans_drift_mm": 0.09137,
        "lost_per_min": 0.0,             # no loss in 2,850 frames (95 % upper bound 2.3 per min)
        "lost_frames": (1, 20),
    },
    "headfusion": {                      # measured: PROVENANCE["headfusion"]
        "rot_jitter_deg": 0.2076,
        "trans_jitter_mm": 0.2996,
        "rot_drift_deg": 0.06505,
        "trans_drift_mm": 0.07899,
        "lost_per_min": 0.0,             # no loss in 450 frames (95 % upper bound 14.8 per min)
        "lost_frames": (1, 20),          # not measured (no stretch observed), unused at rate 0
    },
}

PROVENANCE: dict[str, dict] = {
    "headfusion_ar": {
        "source": "nodgaze.synth.motion.noise_fit (fit_ar_variogram) on HeadFusion (variant headfusion, eta 1.5, "
                  "oracle landmarks + 2 px noise) vs the synthetic RGB-D ground truth (synthetic SFM heads; the BIWI "
                  "scanned head is not an identity of nodgaze.synth.rgbd on this branch)",
        "command": "python -m nodgaze.synth.motion.noise_fit --tracked outputs/headfusion_synthetic/runs/check "
                   "--truth data/cache/rgbd_synthetic/86e200b66687 --max-pose-deg 60 "
                   "--out outputs/noise_fit/headfusion_synthetic.json",
        "source_run": "python evaluate.py experiment=headfusion_synthetic hydra.run.dir=outputs/headfusion_synthetic/runs/check "
                      "(2026-12-14 23:40 UTC, git ab1474c; 3 x 150 frames; mean error 1.17 deg)",
        "date_utc": "2026-12-14",
        "fit": "rotation: jitter 0.260 deg, lag-one correlation 0.70, drift 0.059 deg/frame, variogram rms relative "
               "residual 0.08 (white model 0.18); translation: 0.43 mm, 0.81, 0.013 mm/frame, 0.08 (white 0.27)",
        "spectrum": "share of the rotation error's first-difference power: 0-1 Hz 0.012, 1-2 Hz 0.021, 2-4 Hz 0.077, "
                    "4-8 Hz 0.302, > 8 Hz 0.588",
        "frames": "450: 377 fitted, 52 with ground-truth pose > 60 deg, 21 gross (01_profile_back 95-115), 0 lost",
    },
    "headfusion_biwi_ar": {
        "source": "nodgaze.synth.motion.noise_fit (fit_ar_variogram) on HeadFusion (variant headfusion, eta 1.5, dlib "
                  "initialisation) vs the ground truth of RGB-D renders of the BIWI scanned head biwi01 "
                  "(../shared/fixtures/biwi/hpdb/01.obj; a real head outside the SFM model)",
        "source_runs": "python evaluate.py experiment=headfusion_synthetic 'data.scripts=[speech@biwi01,fast@biwi01,"
                       "profile_back@biwi01]' (seed 42, 150 frames) and seed=1,2 'data.scripts=[speech@biwi01,"
                       "fast@biwi01,profile_back@biwi01,ubipose@biwi01]' data.frames=300 (2026-12-15, git ac08448; "
                       "mean errors 0.50 / 0.56 / 0.54 deg)",
        "command": "python -m nodgaze.synth.motion.noise_fit --tracked <the 11 tracked pose CSVs> --truth <their "
                   "ground truth> --max-pose-deg 60 --out outputs/noise_fit/headfusion_biwi01.json (files renamed "
                   "<seed>_<sequence> to pool the three runs)",
        "date_utc": "2026-12-15",
        "fit": "rotation: jitter 0.270 deg, lag-one correlation 0.32, drift 0.057 deg/frame, variogram rms relative "
               "residual 0.16 (white model 0.20); translation: 0.39 mm, 0.34, 0.091 mm/frame, 0.10 (white 0.14)",
        "spectrum": "share of the rotation error's first-difference power: 0-1 Hz 0.006, 1-2 Hz 0.011, 2-4 Hz 0.104, "
                    "4-8 Hz 0.417, > 8 Hz 0.462",
        "frames": "2,850: 2,268 fitted, 582 with ground-truth pose > 60 deg, 0 gross, 0 lost",
        "per_sequence_rot_jitter_deg": "0.17-0.35 (fast 0.17-0.25, speech 0.25-0.29, UbiPose-like 0.32-0.35)",
    },
    "assumed": {
        "source": "documented assumption (no tracker available when the generator was written)",
    },
    "noisy": {
        "source": "assumption for cross-generator validation (far / side views, thesis §4.5.1); not measured",
    },
    "headfusion": {
        "source": "nodgaze.synth.motion.noise_fit on HeadFusion (variant headfusion, eta 1.5) vs the synthetic "
                  "RGB-D ground truth",
        "command": "python -m nodgaze.synth.motion.noise_fit --tracked outputs/headfusion_synthetic/runs/check "
                   "--truth data/cache/rgbd_synthetic/591b7706b183 --max-pose-deg 60 "
                   "--out outputs/noise_fit/headfusion_synthetic.json",
        "source_run": "python evaluate.py experiment=headfusion_synthetic "
                      "hydra.run.dir=outputs/headfusion_synthetic/runs/check (2026-12-14 07:17 UTC, git 7b07ee0; "
                      "3 sequences x 150 frames: speech, profile_back, fast; mean error 1.15 deg)",
        "date_utc": "2026-12-14",
        "git_commit": "7b07ee0",
        "frames": "450 (0.25 min): 377 fitted, 52 with ground-truth pose > 60 deg, 21 gross failures "
                  "(> 10 deg, 01_profile_back frames 95-115, back view, max 47.0 deg), 0 lost",
        "per_axis": "rotation jitter 0.233/0.227/0.153 deg, drift 0.031/0.108/0.009 deg/frame (head x/y/z); "
                    "translation jitter 0.387/0.261/0.226 mm, drift 0.111/0.058/0.055 mm/frame (camera x/y/z)",
        "first_difference_jitter": "0.163 deg, 0.216 mm (std of first differences / sqrt 2)",
        "variogram_rot_deg2": "lag 1: 0.053, 3: 0.099, 5: 0.104, 7: 0.103, 30: 0.196 (model: 0.090, 0.099, "
                              "0.107, 0.116, 0.213)",
        "lost_per_min_upper95": 14.756,
    },
}
