"""RGB-only head pose against HeadFusion on the same frames of the scanned real head (issue 22; docs/analysis.md
"Which input gives which accuracy").

    make bench ARGS=rgbpose        (or: .venv/bin/python benchmarks/bench_rgbpose.py)

Frames: the synthetic RGB-D benchmark's ``speech`` script (talking, turns, a hand over the face) with the BIWI
scanned head, seed 0, ``BENCH_RGBPOSE_FRAMES`` frames (150), rendered twice with the same motion: ``biwi01``
(textured with the real photo of that person, ``nodgaze.synth.rgbd.identity.scan_photo_texture``) and
``biwi01flat`` (the earlier synthetic albedo, the contrast of the test data). Per rendering, side by side in
one run on the same frames:

- ``headfusion``: HeadFusion on the RGB-D frames (dlib initialisation, the 3DMM fit synchronous so that the
  run does not depend on the machine's load);
- ``identity_fit`` and ``mean_face_pnp``: the two RGB backends of ``analysis.video_pose`` on the frames of
  the mp4 written by ``nodgaze.analysis.inputs.video_from_rgbd_folder`` (what ``analyze.py`` reads), on the
  same dlib detections (``CachedDetector``).

``<render>/<backend>/lag_frames``: the shift (0-6 frames) that best correlates the estimate's frame-to-frame
yaw/pitch change with the truth's: the temporal smoothing's lag (``BENCH_RGBPOSE_SCRIPT=gestures`` measures it
on nods and shakes).

Keys ``<render>/<backend>/pose_*`` are those of ``nodgaze.analysis.rgbpose.pose_detail_metrics`` (what
``analyze.py`` writes into metrics.json: mean of yaw/pitch/roll error over tracked frames, p90,
frame-to-frame, tracked share, per 30° yaw bin, and ``pose_aligned_*`` after one fixed rotation per sequence
and backend, the fitted head frame against the truth's, given to every backend alike, with
``pose_frame_offset_deg`` its angle); ``<render>/<backend>/common_*``: mean, p90 and frame-to-frame error on
the frames all three backends track (a backend that loses the hard frames is otherwise scored on fewer).
Writes ``outputs/bench/rgbpose.json`` (another ``BENCH_RGBPOSE_SCRIPT``: ``rgbpose_<script>.json``); the
checks are issue 22's targets for ``biwi01`` (several fail: this records what the method reaches).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)
sys.path.insert(0, str(ROOT / "src"))

from nodgaze.analysis.inputs import open_input, video_from_rgbd_folder  # noqa: E402
from nodgaze.analysis.rgbpose import CachedDetector, make_rgb_tracker, pose_detail_metrics  # noqa: E402
from nodgaze.core.paths import resolve_shared_dir  # noqa: E402
from nodgaze.geometry import rotation_matrix_to_euler  # noqa: E402
from nodgaze.headpose.facemodel import load_face_model  # noqa: E402
from nodgaze.headpose.init import DlibLandmarkDetector  # noqa: E402
from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder  # noqa: E402
from nodgaze.headpose.tracker import build_tracker  # noqa: E402
from nodgaze.synth.rgbd.generator import RGBDSynthConfig, ensure_synthetic_sequences  # noqa: E402

N_FRAMES = int(os.environ.get("BENCH_RGBPOSE_FRAMES", "150"))
RENDERS = tuple(os.environ.get("BENCH_RGBPOSE_RENDERS", "biwi01,biwi01flat").split(","))
SCRIPT = os.environ.get("BENCH_RGBPOSE_SCRIPT", "speech")


def lag_frames(R, tracked, gt_R, max_lag: int = 6) -> float:
    """How many frames the estimate lags the truth (the smoothing's lag): the shift that best correlates the
    frame-to-frame change of the estimated yaw and pitch with the truth's, over frames tracked on both sides."""
    ok = np.asarray(tracked, bool) & np.isfinite(gt_R).all(axis=(1, 2))
    e = np.degrees(rotation_matrix_to_euler(np.where(ok[:, None, None], R, np.eye(3))))[:, :2]
    g = np.degrees(rotation_matrix_to_euler(np.where(ok[:, None, None], gt_R, np.eye(3))))[:, :2]
    de, dg = np.diff(e, axis=0), np.diff(g, axis=0)
    okd = ok[1:] & ok[:-1]
    best, lag = -np.inf, float("nan")
    for k in range(0, max_lag + 1):
        sel = okd[k:] & okd[:len(okd) - k]
        if sel.sum() < 10:
            continue
        c = float(np.sum(de[k:][sel] * dg[:len(dg) - k][sel]) / np.sqrt(np.sum(de[k:][sel] ** 2)
                                                                      * np.sum(dg[:len(dg) - k][sel] ** 2)))
        if c > best:
            best, lag = c, float(k)
    return lag


def scores(prefix: str, R, tracked, gt_R) -> dict:
    R, tracked = np.asarray(R, np.float64), np.asarray(tracked, bool)
    out = pose_detail_metrics(prefix, R, tracked, gt_R)
    out[f"{prefix}lag_frames"] = lag_frames(R, tracked, gt_R)
    return out


def one_render(scan: str, shared: str, fm, out_dir: Path) -> dict:
    cfg = RGBDSynthConfig(seed=0, scripts=(f"{SCRIPT}@{scan}",), frames=N_FRAMES)
    folder = ensure_synthetic_sequences(ROOT / "data" / "cache", shared, cfg)[0]
    seq = read_rgbd_folder(folder)
    res, runs = {}, {}
    t0 = time.perf_counter()
    with build_tracker({"variant": "headfusion", "detector": "dlib", "fitting_synchronous": True}, shared) as tr:
        r = tr.run(seq)
    runs["headfusion"] = r
    res.update(scores(f"{scan}/headfusion/", r.R, r.tracked, seq.gt_R))
    res[f"{scan}/headfusion/wall_s"] = time.perf_counter() - t0
    video = video_from_rgbd_folder(folder, out_dir / f"{folder.name}.mp4")
    rec = open_input(video)
    det = CachedDetector(DlibLandmarkDetector(upsample=1))
    for kind in ("identity_fit", "mean_face_pnp"):
        t0 = time.perf_counter()
        tracker, _ = make_rgb_tracker(kind, fm, det, shared)
        r = tracker.run(rec.sequence)
        runs[kind] = r
        res.update(scores(f"{scan}/{kind}/", r.R, r.tracked, rec.sequence.gt_R))
        res[f"{scan}/{kind}/wall_s"] = time.perf_counter() - t0
    res[f"{scan}/frames"] = len(seq)
    # on the frames every backend tracks (a backend that loses the hard frames is not scored on fewer)
    common = np.logical_and.reduce([np.asarray(r.tracked, bool) for r in runs.values()])
    res[f"{scan}/common_frames"] = int(common.sum())
    for kind, r in runs.items():
        m = pose_detail_metrics("c/", np.asarray(r.R, np.float64), common, seq.gt_R)
        res[f"{scan}/{kind}/common_mean_error_deg"] = m["c/pose_mean_error_deg"]
        res[f"{scan}/{kind}/common_p90_error_deg"] = m["c/pose_p90_error_deg"]
        res[f"{scan}/{kind}/common_frame_to_frame_error_deg"] = m["c/pose_frame_to_frame_error_deg"]
    return res


def main() -> dict:
    shared = str(resolve_shared_dir(None))
    out_dir = ROOT / "outputs" / "bench" / "rgbpose"
    out_dir.mkdir(parents=True, exist_ok=True)
    fm = load_face_model(shared, n_laplacian=0, with_expressions=True)
    res = {"frames": N_FRAMES, "script": SCRIPT, "renders": list(RENDERS)}
    for scan in RENDERS:
        res.update(one_render(scan, shared, fm, out_dir))
    s = "biwi01/"
    checks = []
    if s + "identity_fit/pose_mean_error_deg" in res:
        hf = res[s + "headfusion/pose_frame_to_frame_error_deg"]
        checks = [
            check("identity_fit_f2f_over_headfusion", res[s + "identity_fit/pose_frame_to_frame_error_deg"] / hf,
                  "<=", 1.5),
            check("identity_fit_over_headfusion_aligned", res[s + "identity_fit/pose_aligned_mean_error_deg"]
                  / res[s + "headfusion/pose_aligned_mean_error_deg"], "<=", 1.5),
            check("identity_fit_p90_deg", res[s + "identity_fit/pose_p90_error_deg"], "<=", 3.0, "deg"),
            check("identity_fit_tracked_ratio", res[s + "identity_fit/pose_tracked_ratio"], ">=", 0.9),
            check("identity_fit_beats_mean_face_common_frames", res[s + "mean_face_pnp/common_mean_error_deg"]
                  - res[s + "identity_fit/common_mean_error_deg"], ">", 0.0, "deg"),
            check("identity_fit_f2f_beats_mean_face", res[s + "mean_face_pnp/pose_frame_to_frame_error_deg"]
                  - res[s + "identity_fit/pose_frame_to_frame_error_deg"], ">", 0.0, "deg"),
        ]
    res["checks"] = checks
    res["load_avg_1min"] = os.getloadavg()[0]
    (ROOT / "outputs" / "bench").mkdir(parents=True, exist_ok=True)
    name = "rgbpose.json" if SCRIPT == "speech" else f"rgbpose_{SCRIPT}.json"  # another script: beside it
    (ROOT / "outputs" / "bench" / name).write_text(json.dumps(res, indent=1, sort_keys=True))
    return res


if __name__ == "__main__":
    r = main()
    for k in sorted(r):
        if any(x in k for x in ("mean_error_deg", "p90_error", "frame_to_frame_error", "tracked_ratio", "offset",
                                "wall_s", "lag", "aligned", "common")) and "yaw_bin" not in k:
            print(f"{k}: {r[k]:.3f}")
    for c in r["checks"]:
        print(c)
