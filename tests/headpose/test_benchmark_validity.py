"""The benchmark the method cannot pass by construction (docs/headpose.md "Out-of-model heads"): out-of-model
and scanned identities, dlib by default, a folder's landmarks only on request, seed-aware significance."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.core.runner import run_task
from nodgaze.headpose.significance import block_bootstrap, compare, sign_flip_p, unit_means
from nodgaze.synth.rgbd import RGBDSynthConfig
from nodgaze.synth.rgbd.head import load_sfm, make_head, make_scan_head
from nodgaze.synth.rgbd.identity import out_of_model_displacement, sfm_fit_residual_mm

# small volume keeps the runs fast; production sizes in conf/headpose/default.yaml
TINY = ["task.video=false", "headpose.tsdf.resolution=[64,64,64]", "headpose.fitting_synchronous=true"]


@pytest.fixture(scope="module")
def sfm(shared_dir):
    return load_sfm(str(shared_dir / "facemodel" / "sfm"))


def _mirror_asymmetry_mm(D: np.ndarray, mean: np.ndarray) -> float:
    """RMS (mm) of a displacement field minus its mirror image (x -> -x at the mirrored vertex)."""
    from scipy.spatial import cKDTree

    s = cKDTree(mean).query(mean * [-1.0, 1.0, 1.0])[1]
    return float(np.sqrt(np.mean(((D - D[s] * [-1.0, 1.0, 1.0]) ** 2).sum(1))))


def test_default_identities_are_out_of_the_sfm_span_and_asymmetric(sfm):
    cfg = RGBDSynthConfig()
    assert cfg.identity == "out_of_model" and "speech@biwi01" in cfg.scripts
    for seed in range(3):
        out = make_head(sfm, np.random.default_rng(seed), cfg.shape_std, deform_mm=cfg.deform_mm,
                        asymmetry_mm=cfg.asymmetry_mm, skull_bump_mm=cfg.skull_bump_mm)
        inside = make_head(sfm, np.random.default_rng(seed), cfg.shape_std)
        # the SFM's best least-squares reconstruction (free scale, small rigid motion) misses by >= 3 mm RMS
        assert sfm_fit_residual_mm(out.face_V, sfm.mean, sfm.basis) >= 3.0
        assert sfm_fit_residual_mm(inside.face_V, sfm.mean, sfm.basis) < 1e-6
        # the added displacement makes left and right differ: a mirror-symmetric field would give 0 here,
        # an independent one sqrt(2) x its RMS
        d = out_of_model_displacement(sfm.mean, sfm.basis, np.random.default_rng(seed), cfg.deform_mm,
                                      cfg.asymmetry_mm)
        rms = np.sqrt(np.mean((d ** 2).sum(1)))
        assert rms == pytest.approx(np.hypot(cfg.deform_mm, cfg.asymmetry_mm))
        assert _mirror_asymmetry_mm(d, sfm.mean) > rms
        # the back of the head is not an exact ellipsoid
        c = inside.skull_V.mean(0)
        r_out, r_in = np.linalg.norm(out.skull_V - c, axis=1), np.linalg.norm(inside.skull_V - c, axis=1)
        assert np.sqrt(np.mean((r_out - r_in) ** 2)) > 2.0


def test_scanned_biwi_head_is_a_full_non_sfm_head(sfm, shared_dir):
    h = make_scan_head("biwi01", shared_dir, sfm, np.random.default_rng(0))
    assert len(h.face_V) == 6918  # the BIWI template (fixtures/README.md)
    lo, hi = h.face_V.min(0), h.face_V.max(0)
    assert hi[2] - lo[2] > 180  # nose to the back of the head: its own skull, not an ellipsoid
    # aligned to the SFM frame: landmarks close to the SFM mean's (another person: cm, not dm)
    d = np.linalg.norm(h.face_V[h.landmarks68] - sfm.mean[sfm.landmarks68], axis=1)
    assert np.median(d) < 8.0
    assert len(h.F) > 0 and len(h.skull_F) > 0


def test_dlib_is_the_default_and_a_folders_landmarks_are_used_only_on_request(compose_cfg, tmp_path):
    """One short sequence of the BIWI scanned head: tracked from dlib by default (metrics.json says so),
    with a low error; a copy whose landmarks_2d.npy says "no face" on every frame still tracks by default
    (the file is not used) and never initialises with headpose.detector=given (the file is used)."""
    cfg = compose_cfg("evaluate", ["experiment=headfusion_synthetic", f"data.root={tmp_path / 'cache'}",
                                   "data.frames=60", "data.max_frames=30", "data.scripts=[speech@biwi01]", *TINY])
    assert cfg.headpose.detector == "dlib"
    run = tmp_path / "run"
    run_task(cfg, cfg.task.fn, run_dir=run)
    m = json.loads((run / "metrics.json").read_text())
    assert m["detector"].startswith("dlib(") and m["00_speech_biwi01/detector"].startswith("dlib(")
    assert m["00_speech_biwi01/detector_found"] >= 1
    assert m["mean_error_deg"] < 6.0 and m["lost_ratio"] < 0.2
    # a generic RGB-D folder with wrong landmarks_2d.npy
    src = next((tmp_path / "cache" / "rgbd_synthetic").glob("*/00_speech_biwi01"))
    folder = tmp_path / "folder"
    shutil.copytree(src, folder)
    lm = np.load(folder / "landmarks_2d.npy")
    np.save(folder / "landmarks_2d.npy", np.full_like(lm, np.nan))  # "no face visible" on every frame
    outs = {}
    for det in ("dlib", "given"):
        c = compose_cfg("evaluate", ["experiment=headfusion_rgbd", f"data.root={folder}", "data.max_frames=6",
                                     *TINY, f"headpose.detector={det}"])
        r = tmp_path / f"run_{det}"
        run_task(c, c.task.fn, run_dir=r)
        outs[det] = json.loads((r / "metrics.json").read_text())
    assert outs["dlib"]["detector"].startswith("dlib(") and outs["dlib"]["lost_ratio"] < 0.2
    assert outs["dlib"]["mean_error_deg"] < 6.0
    assert outs["given"]["detector"] == "given(landmarks_2d.npy)" and outs["given"]["lost_ratio"] == 1.0


def test_oracle_and_given_need_landmarks():
    from nodgaze.headpose.init import make_detector

    with pytest.raises(ConfigError, match="headpose.detector"):
        make_detector("oracle", has_landmarks=False)
    with pytest.raises(ConfigError, match="headpose.detector"):
        make_detector("haar", has_landmarks=True)


def test_block_bootstrap_known_answers():
    rng = np.random.default_rng(0)
    base = {("seq%d" % s, f): float(v) for s in range(12) for f, v in enumerate(rng.gamma(2.0, 1.0, 200))}
    # identical samples: no difference, not distinguishable
    u = unit_means(base, dict(base))
    c = compare(u, [1.0, 1.1, 0.9], [1.0, 1.1, 0.9])
    assert c.diff == 0 and c.ci == (0.0, 0.0) and c.verdict == "not distinguishable"
    # a large shift on every sequence: significant, CI around the shift
    worse = {k: v + 3.0 for k, v in base.items()}
    u = unit_means(worse, base)
    c = compare(u, [4.0, 4.1, 3.9], [1.0, 1.1, 0.9])
    assert c.verdict == "worse" and c.ci[0] == pytest.approx(3.0) and c.p_value == pytest.approx(2 / 2 ** 12)
    # the same shift on 4 sequences only: the sign-flip test cannot go below 2/16
    few = {k: v for k, v in u.items() if k[1] in ("seq0", "seq1", "seq2", "seq3")}
    c = compare(few, [4.0, 4.1, 3.9], [1.0, 1.1, 0.9])
    assert c.p_value == pytest.approx(2 / 16) and c.verdict == "not distinguishable"
    # a gap below the seed-to-seed spread is not distinguishable, whatever the CI
    c = compare(u, [4.0, 1.1, 0.2], [1.0, 1.1, 0.9])
    assert c.verdict == "not distinguishable"


def test_block_bootstrap_resamples_sequences_not_frames():
    """Sequence-level offsets repeated over many frames: a per-frame test calls it significant, the
    bootstrap over sequences (the blocks) does not."""
    from nodgaze.headpose.metrics import paired_z_test

    offsets = [2.0, -1.0, 1.5, -0.8, 1.2, -0.4]  # mean 0.42, sequence-to-sequence std 1.2
    rng = np.random.default_rng(1)
    a, b = {}, {}
    for s, off in enumerate(offsets):
        for f in range(500):
            e = float(rng.gamma(2.0, 1.0))
            a[(f"seq{s}", f)], b[(f"seq{s}", f)] = e + off + float(rng.normal(0, 0.3)), e
    keys = sorted(a)
    assert paired_z_test([a[k] for k in keys], [b[k] for k in keys]).p_value < 1e-6
    u = unit_means(a, b)
    assert len(u) == len(offsets)
    d = [x - y for x, y in u.values()]
    mean, (lo, hi), p = block_bootstrap(d)
    assert mean == pytest.approx(np.mean(offsets), abs=0.05) and lo < 0 < hi and p > 0.2
    assert sign_flip_p(d) > 0.2
