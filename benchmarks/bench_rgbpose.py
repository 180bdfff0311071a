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
  same dlib detections (``CachedDetector``);
- ``identity_fit_before``: the identity fit at the previous defaults (``rgb_fit.neck_speed_mm_s=0``,
  ``rgb_fit.max_landmark_rejects=0``), the before / after of the same run.

``<render>/<backend>/lag_frames``: the shift (0-6 frames) that best correlates the estimate's frame-to-frame
yaw/pitch change with the truth's: the temporal smoothing's lag. ``BENCH_RGBPOSE_SCRIPT=nods`` measures it on
a talking head that nods three times (10°, ~3 Hz) and shakes once (``nod_trajectory``; rendered into
outputs/bench/rgbpose/, not the cache), with ``<render>/<backend>/nod_amplitude_deg`` the mean peak-to-peak
pitch of the nods (``<render>/truth/nod_amplitude_deg`` the true one) and ``<render>/<backend>/nod_gain`` the
least-squares gain of the estimated on the true pitch over the nods (1 = their size; noise does not inflate it
as it does a peak to peak). ``BENCH_RGBPOSE_SEED`` (0): the sequences' seed (another seed: a
``_s<seed>`` suffix on the JSON), so that a setting chosen on one seed is reported on another.
``BENCH_RGBPOSE_RGB_FIT`` (empty): ``key=value`` overrides of ``analysis.rgb_fit`` (``RGBFitConfig``), comma
separated, for the ``identity_fit`` row only (e.g. ``neck_pivot_down_mm=95,neck_pivot_back_mm=95``, the
synthetic heads' own pivot); recorded as ``rgb_fit_overrides`` and a ``_fit-<key><value>...`` suffix on the JSON.

Keys ``<render>/<backend>/pose_*`` are those of ``nodgaze.analysis.rgbpose.pose_detail_metrics`` (what
``analyze.py`` writes into metrics.json: mean of yaw/pitch/roll error over tracked frames, p90,
frame-to-frame, tracked share, per 30° yaw bin, and ``pose_aligned_*`` after one fixed rotation per sequence
and backend, the fitted head frame against the truth's, given to every backend alike, with
``pose_frame_offset_deg`` its angle); ``<render>/<backend>/common_*``: mean, p90 and frame-to-frame error on
the frames HeadFusion, ``identity_fit`` and ``mean_face_pnp`` all track (a backend that loses the hard frames is otherwise scored on fewer).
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
from nodgaze.analysis.rgbpose import CachedDetector, RGBFitConfig, make_rgb_tracker, pose_detail_metrics  # noqa: E402
from nodgaze.core.paths import resolve_shared_dir  # noqa: E402
from nodgaze.geometry import euler_to_rotation_matrix, rotation_matrix_to_euler  # noqa: E402
from nodgaze.headpose.facemodel import load_face_model  # noqa: E402
from nodgaze.headpose.init import DlibLandmarkDetector  # noqa: E402
from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder  # noqa: E402
from nodgaze.headpose.tracker import build_tracker  # noqa: E402
from nodgaze.synth.rgbd.generator import (NECK_PIVOT_HEAD, RGBDSynthConfig, Trajectory,  # noqa: E402
                                          ensure_synthetic_sequences, generate_sequence)

N_FRAMES = int(os.environ.get("BENCH_RGBPOSE_FRAMES", "150"))
RENDERS = tuple(os.environ.get("BENCH_RGBPOSE_RENDERS", "biwi01,biwi01flat").split(","))
SCRIPT = os.environ.get("BENCH_RGBPOSE_SCRIPT", "speech")
SEED = int(os.environ.get("BENCH_RGBPOSE_SEED", "0"))


def rgb_fit_overrides(text: str) -> dict:
    """``BENCH_RGBPOSE_RGB_FIT`` ("k=v,k=v") as ``RGBFitConfig`` keyword arguments, each value of its field's
    type; a clear error naming the variable for an unknown key or a value that does not parse."""
    fields = RGBFitConfig.__dataclass_fields__
    out = {}
    for item in filter(None, (x.strip() for x in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in fields:
            raise SystemExit(f"BENCH_RGBPOSE_RGB_FIT: {item!r} is not key=value with a key of analysis.rgb_fit "
                             f"(RGBFitConfig)")
        default = getattr(RGBFitConfig(), key)
        try:
            out[key] = (value.strip().lower() in ("1", "true", "yes")) if isinstance(default, bool) \
                else type(default)(value.strip())
        except ValueError:
            raise SystemExit(f"BENCH_RGBPOSE_RGB_FIT: {key}={value!r} is not a {type(default).__name__}") from None
    return out


RGB_FIT = rgb_fit_overrides(os.environ.get("BENCH_RGBPOSE_RGB_FIT", ""))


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


NODS = [(20, 39), (60, 79), (110, 129)]  # three 2-cycle nods at ~3 Hz, 10° (frames at 30 fps)
SHAKE = (88, 103)  # one 2-cycle shake, ±14°


def nod_trajectory(n: int, fps: float = 30.0) -> Trajectory:
    """``BENCH_RGBPOSE_SCRIPT=nods``: a still, talking head at 855 mm that nods three times and shakes once
    (the nod detector's input); the smoothing's lag and the nods' amplitude are measured on it."""
    f = np.arange(n, dtype=np.float64)
    yaw, pitch = np.zeros(n), np.zeros(n)
    for a, b in NODS:
        if b < n:
            pitch[a:b + 1] = -10.0 * 0.5 * (1 - np.cos(2 * np.pi * 2 * (f[a:b + 1] - a) / (b - a)))
    a, b = SHAKE
    if b < n:
        yaw[a:b + 1] = 14.0 * np.sin(2 * np.pi * 2 * (f[a:b + 1] - a) / (b - a))
    R = euler_to_rotation_matrix(*np.radians(np.stack([yaw, pitch, np.zeros(n)])))
    t = np.array([0.0, 60.0, 920.0]) - R @ NECK_PIVOT_HEAD
    syl = np.clip(np.sin(2 * np.pi * 4.2 * f / fps), 0, None) ** 1.5  # syllables at 4.2 Hz
    expr = np.zeros((n, 6))
    expr[:, 5] = 0.35 * syl
    return Trajectory(R=R, t=t, jaw=0.22 * syl, expression=expr, hand=np.zeros(n), body_yaw=np.radians(0.25 * yaw),
                      segments=[(0, n - 1, "speaking")])


def nod_amplitude(R, tracked) -> float:
    """Mean peak-to-peak pitch (degrees) over the nods of :data:`NODS` (nan where a nod has lost frames)."""
    pitch = np.degrees(rotation_matrix_to_euler(np.where(np.asarray(tracked)[:, None, None], R, np.eye(3))))[:, 1]
    amp = [np.ptp(pitch[a:b + 1]) if np.all(np.asarray(tracked)[a:b + 1]) else np.nan for a, b in NODS if b < len(R)]
    return float(np.nanmean(amp)) if np.isfinite(amp).any() else float("nan")


def nod_gain(R, tracked, gt_R) -> float:
    """The least-squares gain of the estimated pitch on the true pitch over the nods of :data:`NODS`, each
    taken relative to its own first frame (1 = the nods at their size; unlike the peak-to-peak amplitude,
    frame-to-frame noise does not inflate it); nan where a nod has lost frames."""
    tracked = np.asarray(tracked, bool)
    e = np.degrees(rotation_matrix_to_euler(np.where(tracked[:, None, None], R, np.eye(3))))[:, 1]
    g = np.degrees(rotation_matrix_to_euler(gt_R))[:, 1]
    xs, ys = [], []
    for a, b in NODS:
        if b < len(R) and tracked[a:b + 1].all():
            xs.append(g[a:b + 1] - g[a])
            ys.append(e[a:b + 1] - e[a])
    if not xs:
        return float("nan")
    x, y = np.concatenate(xs), np.concatenate(ys)
    return float(np.sum(x * y) / np.sum(x * x))


def one_render(scan: str, shared: str, fm, out_dir: Path) -> dict:
    if SCRIPT == "nods":
        cfg = RGBDSynthConfig(seed=SEED, frames=N_FRAMES)
        folder = out_dir / (f"nods_{scan}" + (f"_s{SEED}" if SEED else ""))
        if not (folder / "meta.json").is_file():
            generate_sequence(folder, f"nods@{scan}", cfg, shared, seq_seed=SEED, trajectory=nod_trajectory(N_FRAMES))
    else:
        cfg = RGBDSynthConfig(seed=SEED, scripts=(f"{SCRIPT}@{scan}",), frames=N_FRAMES)
        folder = ensure_synthetic_sequences(ROOT / "data" / "cache", shared, cfg)[0]
    seq = read_rgbd_folder(folder)
    res, runs = {}, {}
    t0 = time.perf_counter()
    with build_tracker({"variant": "headfusion", "detector": "dlib", "fitting_synchronous": True}, shared) as tr:
        r = tr.run(seq)
    runs["headfusion"] = r
    res.update(scores(f"{scan}/headfusion/", r.R, r.tracked, seq.gt_R))
    res[f"{scan}/headfusion/wall_s"] = time.perf_counter() - t0
    stem = folder.name if not SEED or folder.name.endswith(f"_s{SEED}") else f"{folder.name}_s{SEED}"  # one per seed
    video = video_from_rgbd_folder(folder, out_dir / f"{stem}.mp4")
    rec = open_input(video)
    det = CachedDetector(DlibLandmarkDetector(upsample=1))
    for kind in ("identity_fit", "identity_fit_before", "mean_face_pnp"):
        t0 = time.perf_counter()
        before = kind == "identity_fit_before"  # the previous defaults: no neck prior, dlib's landmarks never outvoted
        cfg = (RGBFitConfig(neck_speed_mm_s=0.0, max_landmark_rejects=0) if before
               else RGBFitConfig(**RGB_FIT) if kind == "identity_fit" and RGB_FIT else None)
        tracker, _ = make_rgb_tracker("identity_fit" if before else kind, fm, det, shared, cfg)
        r = tracker.run(rec.sequence)
        runs[kind] = r
        res.update(scores(f"{scan}/{kind}/", r.R, r.tracked, rec.sequence.gt_R))
        res[f"{scan}/{kind}/wall_s"] = time.perf_counter() - t0
    res[f"{scan}/frames"] = len(seq)
    # on the frames every backend tracks (a backend that loses the hard frames is not scored on fewer)
    common = np.logical_and.reduce([np.asarray(r.tracked, bool) for k, r in runs.items() if k != "identity_fit_before"])
    res[f"{scan}/common_frames"] = int(common.sum())
    for kind, r in runs.items():
        m = pose_detail_metrics("c/", np.asarray(r.R, np.float64), common, seq.gt_R)
        res[f"{scan}/{kind}/common_mean_error_deg"] = m["c/pose_mean_error_deg"]
        res[f"{scan}/{kind}/common_p90_error_deg"] = m["c/pose_p90_error_deg"]
        res[f"{scan}/{kind}/common_frame_to_frame_error_deg"] = m["c/pose_frame_to_frame_error_deg"]
        if SCRIPT == "nods":
            res[f"{scan}/{kind}/nod_amplitude_deg"] = nod_amplitude(np.asarray(r.R, np.float64), r.tracked)
            res[f"{scan}/{kind}/nod_gain"] = nod_gain(np.asarray(r.R, np.float64), r.tracked, seq.gt_R)
    if SCRIPT == "nods":
        res[f"{scan}/truth/nod_amplitude_deg"] = nod_amplitude(seq.gt_R, np.ones(len(seq), bool))
    return res


def main() -> dict:
    shared = str(resolve_shared_dir(None))
    out_dir = ROOT / "outputs" / "bench" / "rgbpose"
    out_dir.mkdir(parents=True, exist_ok=True)
    fm = load_face_model(shared, n_laplacian=0, with_expressions=True)
    out = {"frames": N_FRAMES, "script": SCRIPT, "renders": list(RENDERS), "seed": SEED, "rgb_fit_overrides": RGB_FIT}
    for scan in RENDERS:
        out.update(one_render(scan, shared, fm, out_dir))
    s = "biwi01/"
    checks = []
    if s + "identity_fit/pose_mean_error_deg" in out:
        hf = out[s + "headfusion/pose_frame_to_frame_error_deg"]
        checks = [
            check("identity_fit_f2f_over_headfusion", out[s + "identity_fit/pose_frame_to_frame_error_deg"] / hf,
                  "<=", 1.5),
            check("identity_fit_over_headfusion_aligned", out[s + "identity_fit/pose_aligned_mean_error_deg"]
                  / out[s + "headfusion/pose_aligned_mean_error_deg"], "<=", 1.5),
            check("identity_fit_p90_deg", out[s + "identity_fit/pose_p90_error_deg"], "<=", 3.0, "deg"),
            check("identity_fit_tracked_ratio", out[s + "identity_fit/pose_tracked_ratio"], ">=", 0.9),
            check("identity_fit_beats_mean_face_common_frames", out[s + "mean_face_pnp/common_mean_error_deg"]
                  - out[s + "identity_fit/common_mean_error_deg"], ">", 0.0, "deg"),
            check("identity_fit_beats_mean_face", out[s + "mean_face_pnp/pose_mean_error_deg"]
                  - out[s + "identity_fit/pose_mean_error_deg"], ">", 0.0, "deg"),
            check("identity_fit_f2f_beats_mean_face", out[s + "mean_face_pnp/pose_frame_to_frame_error_deg"]
                  - out[s + "identity_fit/pose_frame_to_frame_error_deg"], ">", 0.0, "deg"),
        ]
    if s + "identity_fit/nod_amplitude_deg" in out:  # the nods reach the nod detector at their size
        checks.append(check("identity_fit_nod_amplitude_ratio", out[s + "identity_fit/nod_amplitude_deg"]
                            / out[s + "truth/nod_amplitude_deg"], ">=", 0.8))
        checks.append(check("identity_fit_nod_gain", out[s + "identity_fit/nod_gain"], ">=", 0.8))
    out["checks"] = checks
    out["load_avg_1min"] = os.getloadavg()[0]
    (ROOT / "outputs" / "bench").mkdir(parents=True, exist_ok=True)
    name = "rgbpose.json" if SCRIPT == "speech" else f"rgbpose_{SCRIPT}.json"  # another script: beside it
    if SEED:
        name = name.replace(".json", f"_s{SEED}.json")
    if RGB_FIT:
        name = name.replace(".json", "_fit-" + "-".join(f"{k}{v}" for k, v in RGB_FIT.items()) + ".json")
    (ROOT / "outputs" / "bench" / name).write_text(json.dumps(out, indent=1, sort_keys=True))
    return out


if __name__ == "__main__":
    r = main()
    for k in sorted(r):
        if any(x in k for x in ("mean_error_deg", "p90_error", "frame_to_frame_error", "tracked_ratio", "offset",
                                "wall_s", "lag", "aligned", "common", "amplitude", "gain")) and "yaw_bin" not in k:
            print(f"{k}: {r[k]:.3f}")
    for c in r["checks"]:
        print(c)
