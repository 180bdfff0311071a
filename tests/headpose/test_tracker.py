"""HeadFusion tracker (thesis §3.3-3.5): initialisation on the real BIWI frame, tracking a rendered
sequence, bad frames, configuration and variants."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.geometry import euler_to_rotation_matrix, relative_rotation_angle_deg
from nodgaze.headpose.facemodel import load_face_model
from nodgaze.headpose.init import DlibLandmarkDetector, pose_from_landmarks
from nodgaze.headpose.render import default_intrinsics, render_face_sequence
from nodgaze.headpose.tracker import build_tracker, tracker_config
from nodgaze.headpose.types import RGBDFrame, RGBDSequence
from nodgaze.headpose.variants import VARIANTS, resolve_variant

W, H = 320, 240
K = default_intrinsics(W, H)
SMALL = {  # small volume and short fits keep the test fast; production sizes in conf/headpose/default.yaml
    "detector": "oracle", "oracle_noise_px": 1.0, "fitting_synchronous": True,
    "tsdf": {"resolution": [64, 64, 64], "min_weight": 5},
    "fitting": {"schedule": [8.0, 2.0, 1.0]},
}


@pytest.fixture(scope="module")
def fm(shared_dir):
    return load_face_model(shared_dir)


@pytest.fixture(scope="module")
def biwi(shared_dir):
    from nodgaze.headpose.io.biwi import read_biwi_frame

    return read_biwi_frame(shared_dir / "fixtures" / "biwi" / "hpdb" / "01", 3)


@pytest.fixture(scope="module")
def sequence(fm):
    n = 30
    s = np.linspace(0.0, 1.0, n)
    alpha = np.zeros(50)
    alpha[:8] = 0.5 * np.random.default_rng(3).normal(size=8)
    poses = [(euler_to_rotation_matrix(np.radians(22 * np.sin(2 * np.pi * x)), np.radians(8 * np.sin(4 * np.pi * x)),
                                       np.radians(3 * x)), np.array([25 * np.sin(3 * x), 5.0 * x, 750.0 - 30 * x]))
             for x in s]
    return render_face_sequence(fm, fm.shape(alpha), poses, K, W, H)


def _errors(results, seq):
    return np.array([relative_rotation_angle_deg(r.R_cam_head, g) if r.tracked else np.nan
                     for r, g in zip(results, seq.gt_R)])


def test_dlib_initialisation_on_the_biwi_frame(biwi, fm):
    frame, gt_R, _ = biwi
    det = DlibLandmarkDetector()
    lm = det.detect(frame)
    assert det.last_box == (295, 226, 384, 315)  # fixtures/README.md
    np.testing.assert_allclose(lm[30], [341, 272], atol=3)
    init = pose_from_landmarks(lm, frame.depth, frame.K, fm.mean, fm.landmark_ibug, fm.landmark_vertices)
    assert init.num_points >= 40 and relative_rotation_angle_deg(init.R, gt_R) < 5.0
    # the tracker's first frame: detection + rigid fit + ICP refinement
    with build_tracker({"variant": "mean_shape"}, detector=det) as tr:
        r = tr.process(frame)
    assert r.tracked and r.status == "init"
    assert relative_rotation_angle_deg(r.R_cam_head, gt_R) < 5.0
    assert r.timings_ms["detection"] > 0 and np.isfinite(r.landmarks_2d[30]).all()


@pytest.mark.parametrize("variant", ["headfusion", "mean_shape"])
def test_tracks_a_rendered_sequence(sequence, variant):
    with build_tracker({**SMALL, "variant": variant}) as tr:
        res = tr.run(sequence).frames
        vertices, triangles = tr.mesh()
    assert all(r.tracked for r in res)
    assert res[0].status == "init" and {r.status for r in res[1:]} == {"tracked"}
    err = _errors(res, sequence)
    terr = np.linalg.norm(np.stack([r.t_cam_head for r in res]) - sequence.gt_t, axis=1)
    assert np.mean(err) < 3.0 and np.max(err) < 4.5
    assert np.mean(terr) < 5.0
    # bounds that tell the variants apart on the second half, once the fit has adapted to the (non-mean)
    # face: measured headfusion 1.63° / 0.52 mm, mean_shape 2.52° / 0.98 mm (fitting synchronous)
    late_r, late_t = np.mean(err[15:]), np.mean(terr[15:])
    if variant == "headfusion":
        assert late_r < 2.0 and late_t < 0.75
    else:
        assert late_r > 2.2 and late_t > 0.8
    assert set(res[5].timings_ms) >= {"klt", "icp", "reconstruction", "detection"}
    assert res[5].timings_ms["klt"] > 0 and res[5].timings_ms["icp"] > 0
    if variant == "headfusion":
        assert len(vertices) > 1000 and triangles.shape[1] == 3 and res[5].timings_ms["reconstruction"] > 0
        assert tr.worker.num_fits >= 1
    else:
        assert len(vertices) == 0


def test_bad_frames_are_lost_not_fatal(sequence):
    frames = list(sequence.frames[:8])
    f = frames[3]
    frames[3] = RGBDFrame(f.index, f.time_s, f.rgb, np.zeros_like(f.depth), f.K, f.landmarks_2d)
    frames[5] = RGBDFrame(frames[5].index, frames[5].time_s, frames[5].rgb, frames[5].depth,
                          np.full((3, 3), np.nan), frames[5].landmarks_2d)

    class Broken:
        index, time_s = 6, 0.2

    frames[6] = Broken()  # anything that makes the tracker raise
    seq = RGBDSequence("bad", frames, gt_R=sequence.gt_R[:8], gt_t=sequence.gt_t[:8])
    with build_tracker({**SMALL, "variant": "mean_shape"}) as tr:
        res = tr.run(seq).frames
    assert len(res) == 8
    assert [r.tracked for r in res] == [True, True, True, False, True, False, False, True]
    assert res[3].status.startswith("bad_frame") and "depth" in res[3].status
    assert res[5].status.startswith("bad_frame") and "K" in res[5].status
    assert res[6].status.startswith("bad_frame")
    assert res[4].status == "redetected" and res[7].status == "redetected"
    assert np.isnan(res[3].R_cam_head).all()
    assert np.nanmax(_errors(res, seq)) < 4.5


def test_lost_when_the_face_leaves(sequence):
    frames = list(sequence.frames[:4])
    f = frames[2]
    # the head jumps 30 cm away: ICP weights collapse (eq. 3.4) and the oracle finds no landmarks
    frames[2] = RGBDFrame(f.index, f.time_s, np.zeros_like(f.rgb), np.where(f.depth < 1000, 1300.0, f.depth)
                          .astype(np.float32), f.K, None)
    with build_tracker({**SMALL, "variant": "mean_shape", "use_klt": False}) as tr:
        res = tr.run(RGBDSequence("leave", frames)).frames
    assert [r.status for r in res] == ["init", "tracked", "lost", "redetected"]


def test_config_and_variants(compose_cfg):
    assert set(VARIANTS) >= {"mean_shape", "3dmm", "sfm_id", "sfm_exp", "fhm", "headfusion", "no_correction",
                             "no_klt", "no_sym", "no_fitting", "no_klt_lap_sym"}
    assert resolve_variant("headfusion", {"use_klt": False}) == VARIANTS["no_klt"]
    assert resolve_variant("no_klt_lap_sym")["use_symmetry"] is False
    with pytest.raises(ConfigError, match="variant"):
        resolve_variant("nope")
    with pytest.raises(ConfigError, match="icp.max_iter"):
        tracker_config({"icp": {"max_iter": 3}})
    with pytest.raises(ConfigError, match="eta"):
        tracker_config({"eta": -1})
    with pytest.raises(ConfigError, match="icp.max_iterations"):
        tracker_config({"icp": {"max_iterations": 2.5}})
    assert tracker_config({"klt": {"gamma": "2.0e4"}}).klt.gamma == 2.0e4  # YAML 1.1 string float
    # every default lives in the dataclass: the YAML file only selects the schema
    from pathlib import Path

    import yaml

    from nodgaze.headpose.tracker import TrackerConfig

    conf = Path(__file__).resolve().parents[2] / "conf" / "headpose" / "default.yaml"
    assert yaml.safe_load(conf.read_text()) == {"defaults": ["tracker_schema", "_self_"]}
    assert tracker_config({}) == TrackerConfig() and tracker_config(None).detector == "dlib"
    cfg = compose_cfg("evaluate", ["+headpose=default", "headpose.variant=no_sym", "headpose.eta=0.5",
                                   "headpose.c=10"])
    tc = tracker_config(cfg.headpose)
    assert tc.variant == "no_sym" and tc.eta == 0.5 and tc.fitting.c == 10.0
    assert tc.flags["use_symmetry"] is False and tc.fitting.use_symmetry is False
    assert tc.tsdf.resolution == (128, 128, 128) and tc.icp.d_max_mm == 40.0 and tc.klt.n_random == 80
    exp = tracker_config({"variant": "sfm_exp"})
    assert exp.fitting.use_expressions and not exp.flags["use_reconstruction"]


def test_pose_bias_correction_recovers_a_misaligned_reconstruction(sequence, fm):
    """§3.5.4: a reconstruction mapped with a wrong correction is re-aligned to the 3DMM by ICP on its
    rendered depth image (face = the 3DMM mean, so the right correction is the identity)."""
    from nodgaze.geometry import rodrigues_to_rotation_matrix

    seq = render_face_sequence(fm, fm.mean, list(zip(sequence.gt_R[:20], sequence.gt_t[:20])), K, W, H)
    cfg = {**SMALL, "variant": "headfusion", "use_fitting": False, "schedule": {"correction_every": 10}}
    with build_tracker(cfg) as tr:
        res = tr.run(seq).frames
        assert all(r.tracked for r in res)
        assert relative_rotation_angle_deg(tr.C_R, np.eye(3)) < 0.3 and np.linalg.norm(tr.C_t) < 1.0
        dR = rodrigues_to_rotation_matrix(np.radians(4.0) * np.array([0.6, 0.8, 0.0]))
        tr.C_R, tr.C_t = dR, np.array([4.0, -3.0, 2.0])
        tr._correct_bias(K, W, H)
        assert relative_rotation_angle_deg(tr.C_R, np.eye(3)) < 0.3
        assert np.linalg.norm(tr.C_t) < 1.0


def test_headpose_imports_no_torch():
    import subprocess
    import sys

    code = ("import sys, nodgaze.headpose.tracker, nodgaze.headpose.render; "
            "sys.exit(1 if 'torch' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_correction_runs_on_its_own_schedule(sequence, monkeypatch):
    """The correction period (frames) is independent of the fusion schedule (every frame, then every 5th)."""
    cfg = {**SMALL, "variant": "headfusion", "use_fitting": False,
           "schedule": {"fuse_all_until": 6, "fuse_every": 5, "correction_every": 4}}
    calls = []
    with build_tracker(cfg) as tr:
        monkeypatch.setattr(tr, "_correct_bias", lambda K, W, H: calls.append(tr._n_frames))
        tr.volume.cfg = type(tr.volume.cfg)(**{**tr.volume.cfg.__dict__, "min_weight": 1.0})
        tr.run(RGBDSequence("s", sequence.frames[:17]))
    assert calls == [4, 8, 12, 16]


def test_the_reconstruction_thread_is_deterministic_and_one_frame_behind(sequence):
    """headpose.reconstruction_thread (analyze.py's default): the model update of frame t runs beside the
    tracking of t+1, whose ICP registers against the model as of t-1. Two runs give the same poses to the
    last digit (the results are adopted at fixed frames, the samples drawn from their own generator); the
    poses stay within a fraction of a degree of the thesis order's, as accurate; off (the tracker's default,
    evaluate.py) is the thesis order."""
    assert tracker_config({}).reconstruction_thread is None  # the entry point decides; the tracker runs it off

    def run(threaded):
        with build_tracker({**SMALL, "variant": "headfusion", "reconstruction_thread": threaded}) as tr:
            res = tr.run(sequence).frames
            return res, tr.volume.num_fused, len(tr.mesh()[0]), tr._recon_pool is not None

    on1, on2, off = run(True), run(True), run(None)
    assert on1[3] and not off[3]
    R1, R2, R0 = (np.stack([r.R_cam_head for r in x[0]]) for x in (on1, on2, off))
    np.testing.assert_array_equal(R1, R2)
    assert on1[1] == off[1] == len(sequence.frames)  # every frame fused (the first 300), none lost
    assert not np.array_equal(R1, R0)  # the model really is one update behind
    diff = [relative_rotation_angle_deg(a, b) for a, b in zip(R1, R0)]
    assert max(diff) < 0.5  # measured: see docs/analysis.md "Speed"
    e1, e0 = _errors(on1[0], sequence), _errors(off[0], sequence)
    assert all(r.tracked for r in on1[0]) and np.mean(e1) < 3.0 and abs(np.mean(e1) - np.mean(e0)) < 0.2
    assert on1[2] > 1000
    # the worker's CPU time is in the frames' reconstruction stage
    assert sum(r.timings_ms["reconstruction_cpu"] for r in on1[0]) > 0.5 * sum(r.timings_ms["reconstruction_cpu"] for r in off[0])


def test_the_start_up_schedule_keys(sequence, monkeypatch):
    """headpose.schedule.startup_fuse_every / startup_surface_every (analyze.py's start-up, docs/analysis.md
    "Speed"): 1 / 1 is the thesis's order (every frame fused, the head model's samples after each fusion);
    2 fuses every 2nd start-up frame; 3 recomputes the surface points after every 3rd start-up fusion and
    after the start-up's last; both track the sequence as accurately as the thesis order. A value below 1
    is refused naming the key."""
    from nodgaze.headpose.tsdf import TSDFVolume

    # null: the entry point decides (the tracker, train/evaluate: every frame; analyze.py: 2)
    assert tracker_config({}).schedule.startup_fuse_every is None and tracker_config({}).schedule.startup_surface_every == 1
    with pytest.raises(ConfigError, match="headpose.schedule.startup_surface_every"):
        tracker_config({"schedule": {"startup_surface_every": 0}})
    calls = []
    orig = TSDFVolume.surface_points
    monkeypatch.setattr(TSDFVolume, "surface_points", lambda self, *a: calls.append(self.num_fused) or orig(self, *a))

    def run(**sched):
        calls.clear()
        cfg = {**SMALL, "variant": "headfusion", "schedule": {"fuse_all_until": 20, **sched}}
        with build_tracker(cfg) as tr:
            res = tr.run(sequence).frames
            return res, tr.volume.num_fused, list(calls)

    thesis, f2, s3 = run(), run(startup_fuse_every=2), run(startup_surface_every=3)
    assert run(startup_fuse_every=1)[1:] == thesis[1:]
    n = len(sequence.frames)  # 30: 20 start-up frames, then every 5th (20, 25)
    assert thesis[1] == 20 + 2 and thesis[2] == list(range(1, 23))
    assert f2[1] == 10 + 2  # start-up frames 0, 2, ..., 18
    assert s3[1] == thesis[1] and s3[2] == [1, 4, 7, 10, 13, 16, 19, 20, 21, 22]  # after fusions 1, 4, ..., the 20th, then each
    e0 = np.mean(_errors(thesis[0], sequence))
    for res, *_ in (f2, s3):
        assert all(r.tracked for r in res) and len(res) == n
        assert abs(np.mean(_errors(res, sequence)) - e0) < 0.3


def test_the_face_search_falls_back_to_more_upsampling(biwi):
    """DlibLandmarkDetector(upsample=0, fallback_upsample=1) (analysis.eye_corner_upsample=0): a face of
    ~90 px is found by the cheap search (box within a few px of the default search's); at half the size
    (~45 px, below upsample 0's 80-px window) that search finds nothing and the fallback gives exactly what
    upsample 1 alone gives."""
    import types

    import cv2

    frame = biwi[0]
    cheap, full = DlibLandmarkDetector(upsample=0), DlibLandmarkDetector(upsample=1)
    both = DlibLandmarkDetector(upsample=0, fallback_upsample=1)
    assert both.detect(frame) is not None and cheap.detect(frame) is not None and full.detect(frame) is not None
    assert both.last_box == cheap.last_box and np.abs(np.subtract(both.last_box, full.last_box)).max() <= 4
    small = types.SimpleNamespace(rgb=cv2.resize(np.asarray(frame.rgb), None, fx=0.5, fy=0.5,
                                                 interpolation=cv2.INTER_AREA))
    assert cheap.detect(small) is None
    lm_full, lm_both = full.detect(small), both.detect(small)
    assert lm_full is not None and both.last_box == full.last_box
    np.testing.assert_array_equal(lm_both, lm_full)
    assert "then upsample=1" in both.describe() and DlibLandmarkDetector(upsample=1, fallback_upsample=1).fallback_upsample is None
