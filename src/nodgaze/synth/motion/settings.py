"""Named generator settings of the conversation generator: the regimes of the cross-generator validation.

Each setting is a dictionary of :class:`~nodgaze.synth.motion.conversation.MotionConfig` overrides. They
span what people do with their heads in conversation (docs/nod.md, "Training data", with the sources):

- ``classic``: the embedded benchmark generator of the thesis reproduction (nods 1-2.2 Hz, 1-4 cycles,
  down first; no turns or posture shifts) — the motion ``nod_synthetic`` has always used;
- ``conversation``: the widened repertoire at a middle regime — nods of 1-5 cycles at 1.5-3 Hz with the
  amplitude declining over the cycles, up-first nods, single acknowledgement dips, nods during slow turns,
  shakes of 1-4 cycles, turns to a second person, posture shifts, speech motion;
- the held-out families, each ``conversation`` with one axis moved out of its range:
  ``fast_small`` (listener "fast nodding", 2.5-4 Hz, 2-8°), ``slow_large`` (1.5-2 Hz, 10-20°),
  ``side_view`` (camera 45-75° to the side, either side), ``busy`` (3-4 turns per minute, posture shifts,
  look-downs, nods during turns, strong speech motion), ``noisy`` (the assumed ``noisy`` tracker preset:
  more jitter, lost stretches), ``fps15`` / ``fps60`` (other frame rates; the detector resamples);
- ``tracker_mix`` (training coverage, issue 14): ``conversation`` with the measured, correlated HeadFusion
  noise (``headfusion_ar``) scaled per person by a log-uniform factor in 0.5-5 (0.1-1° rotation,
  0.15-1.5 mm translation jitter) — domain randomisation of the tracker;
- ``tracker_real``: the same with HeadFusion's noise on renders of a real scanned head (``headfusion_biwi_ar``,
  BIWI ``biwi01``, dlib initialisation), scaled 0.5-5x per person;
- ``val_mix``: a **validation** combination of several shifted axes at once (20 fps, cameras 20-50° to the
  side, nods 2-3.5 Hz and 3-14°, 2 turns per minute, 1.5x the measured noise, 1 lost stretch per minute) —
  held out like the others. It shares the idea of ``test_mix`` (several axes shifted at once), not its
  values; ``test_mix`` is never used to choose anything;
- ``test_mix``: the **test** setting, never used for training or tuning — 25 fps, cameras 25-60° to the
  side, nods 1.5-4 Hz and 2-16°, a busy listener with turns, the ``assumed`` tracker noise.
"""

from __future__ import annotations

from dataclasses import fields

from nodgaze.synth.motion.conversation import MotionConfig, motion_config_from_dict

__all__ = ["GENERATOR_SETTINGS", "HOLDOUT_SETTINGS", "setting_config"]

_CONVERSATION = {
    "nod_hz": (1.5, 3.0),
    "obvious_amp_deg": (5.0, 12.0),
    "subtle_amp_deg": (2.0, 4.0),
    "multi_nod_cycles": (2, 5),
    "up_first_p": 0.2,
    "ack_p": 0.3,
    "nod_in_turn_p": 0.15,
    "shake_cycles": (1, 4),
    "shake_rate": (1.5, 1.5),
    "turn_rate": (1.0, 2.0),
    "posture_rate": (0.5, 0.5),
}

GENERATOR_SETTINGS: dict[str, dict] = {
    "classic": {},
    "conversation": dict(_CONVERSATION),
    "fast_small": {**_CONVERSATION, "nod_hz": (2.5, 4.0), "obvious_amp_deg": (4.0, 8.0),
                   "subtle_amp_deg": (2.0, 3.0)},
    "slow_large": {**_CONVERSATION, "nod_hz": (1.5, 2.0), "obvious_amp_deg": (10.0, 20.0),
                   "subtle_amp_deg": (3.0, 6.0)},
    "side_view": {**_CONVERSATION, "view_yaw_deg": (45.0, 75.0), "view_yaw_mirror": True,
                  "view_pitch_deg": (-20.0, 10.0)},
    "busy": {**_CONVERSATION, "turn_rate": (3.0, 4.0), "posture_rate": (1.5, 1.5), "stroke_rate": (3.0, 4.0),
             "nod_in_turn_p": 0.4, "jitter_deg": 1.5, "rock_rate": (1.5, 1.5)},
    "noisy": {**_CONVERSATION, "noise": "noisy"},
    "fps15": {**_CONVERSATION, "fps": 15.0},
    "fps60": {**_CONVERSATION, "fps": 60.0},
    "tracker_mix": {**_CONVERSATION, "noise": "headfusion_ar", "noise_scale": (0.5, 5.0)},
    "tracker_real": {**_CONVERSATION, "noise": "headfusion_biwi_ar", "noise_scale": (0.5, 5.0)},
    "val_mix": {**_CONVERSATION, "fps": 20.0, "view_yaw_deg": (20.0, 50.0), "view_yaw_mirror": True,
                "nod_hz": (2.0, 3.5), "obvious_amp_deg": (5.0, 14.0), "subtle_amp_deg": (2.0, 4.0),
                "turn_rate": (2.0, 2.0), "posture_rate": (1.0, 1.0), "nod_in_turn_p": 0.25,
                "noise": {"preset": "headfusion_ar", "rot_jitter_deg": 0.3, "trans_jitter_mm": 0.45,
                          "lost_per_min": 1.0, "lost_frames": (3, 20)}},
    "test_mix": {**_CONVERSATION, "fps": 25.0, "view_yaw_deg": (25.0, 60.0), "view_yaw_mirror": True,
                 "nod_hz": (1.5, 4.0), "obvious_amp_deg": (4.0, 16.0), "subtle_amp_deg": (2.0, 4.0),
                 "turn_rate": (2.0, 3.0), "posture_rate": (1.0, 1.0), "nod_in_turn_p": 0.3, "noise": "assumed"},
}

# the families held out one at a time by the cross-generator validation (model selection)
HOLDOUT_SETTINGS = ("conversation", "fast_small", "slow_large", "side_view", "busy", "noisy", "fps15", "fps60",
                    "tracker_mix", "tracker_real", "val_mix")


def setting_config(name: str, duration_s: float | None = None, noise: str | None = None, params: dict | None = None):
    """The :class:`MotionConfig` of setting ``name``, then ``noise`` (a preset name, or None for the
    setting's), then ``params`` (MotionConfig fields; ``noise`` there may be a mapping of TrackerNoise
    fields with an optional ``preset``); unknown names or fields raise ``ValueError``."""
    if name not in GENERATOR_SETTINGS:
        raise ValueError(f"unknown generator setting {name!r}; known: {sorted(GENERATOR_SETTINGS)}")
    d = dict(GENERATOR_SETTINGS[name])
    if isinstance(d.get("noise"), dict):
        d["noise"] = dict(d["noise"])
    if noise is not None:
        d["noise"] = noise
    extra = dict(params or {})
    if isinstance(extra.get("noise"), dict):
        nz = dict(extra.pop("noise"))
        base = d.get("noise")
        d["noise"] = {**base, **nz} if isinstance(base, dict) else {"preset": base, **nz}
    d.update(extra)
    if duration_s is not None:
        d["duration_s"] = float(duration_s)
    known = {f.name for f in fields(MotionConfig)}
    bad = set(d) - known
    if bad:
        raise ValueError(f"unknown motion generator parameter(s): {sorted(bad)}")
    return motion_config_from_dict(d)
