"""Guard: HeadFusion beats the trivial tracker, the mean-shape tracker (no fitting, no reconstruction: the
SFM mean face registered by the same KLT + ICP), on the same frames of a head the face model cannot
represent (an SFM identity plus a smooth displacement outside the SFM span, as the synthetic benchmark's
faces; ``nodgaze.synth.rgbd.identity``). ``NODGAZE_GUARD_SWAP=1`` scores the mean-shape tracker in
HeadFusion's place (the check that the guard fails)."""

from __future__ import annotations

import os

import numpy as np
import pytest

from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.render import default_intrinsics, render_face_sequence
from nodgaze.headpose.tracker import build_tracker
from nodgaze.synth.rgbd.identity import out_of_model_displacement

SWAP = bool(os.environ.get("NODGAZE_GUARD_SWAP"))
W, H = 320, 240
YAW, DEF, NF = 22.0, 3.0, 30  # yaw amplitude (deg), out-of-span displacement RMS (mm), frames
SMALL = {"detector": "oracle", "oracle_noise_px": 1.0, "fitting_synchronous": True,
         "tsdf": {"resolution": [64, 64, 64], "min_weight": 5}, "fitting": {"schedule": [8.0, 2.0, 1.0]}}


@pytest.fixture(scope="module")
def out_of_model_sequence(shared_dir):
    fm = load_face_model(shared_dir)
    alpha = np.zeros(fm.n_shape)
    alpha[:8] = 0.5 * np.random.default_rng(3).normal(size=8)
    V = fm.shape(alpha)
    if DEF > 0:
        V = V + out_of_model_displacement(fm.mean, fm.shape_basis.reshape(-1, fm.n_shape), np.random.default_rng(5),
                                          DEF, DEF * 2 / 3)
    s = np.linspace(0.0, 1.0, NF)
    poses = [(euler_to_rotation_matrix(np.radians(YAW * np.sin(2 * np.pi * x)), np.radians(8 * np.sin(4 * np.pi * x)),
                                       np.radians(3 * x)),
              np.array([25 * np.sin(3 * x), 5.0 * x, 750.0 - 30 * x])) for x in s]
    return render_face_sequence(fm, V, poses, default_intrinsics(W, H), W, H, seed=0)


def _mean_error(variant, seq) -> tuple[float, int]:
    with build_tracker({**SMALL, "variant": variant}) as tr:
        res = tr.run(seq).frames
    err = [relative_rotation_angle_deg(r.R_cam_head, g) if r.tracked else 90.0  # a lost frame counts as a miss
           for r, g in zip(res, seq.gt_R)]
    return float(np.mean(err[len(err) // 2:])), sum(r.tracked for r in res)  # once the fit has adapted


def test_headfusion_beats_the_mean_shape_tracker(out_of_model_sequence):
    seq = out_of_model_sequence
    hf, hf_tracked = _mean_error("headfusion", seq)
    ms, _ = _mean_error("mean_shape", seq)
    if SWAP:
        hf = ms
    print(f"second-half rotation error: headfusion {hf:.2f}°, mean_shape {ms:.2f}° ({hf_tracked}/{len(seq)} tracked)")
    assert hf_tracked == len(seq)
    # measured: headfusion 2.55°, mean_shape 3.34° (ratio 0.76; the same face without the out-of-span
    # displacement: 1.64° vs 2.52°)
    assert hf <= 0.85 * ms, (hf, ms)
