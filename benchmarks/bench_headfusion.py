"""HeadFusion speed (thesis §3.7.4) and our ICP / TSDF side by side with Open3D's.

    make bench ARGS=headfusion        (or: .venv/bin/python benchmarks/bench_headfusion.py)

Frames: the SFM mean face rendered at 640x480 (Kinect-like intrinsics) with a known pose along a smooth
trajectory, textured, in front of a static background plane (``nodgaze.headpose.render``). Writes
``outputs/bench/headfusion.json``:

- ``*_cpu_ms_median``: the same stages in thread CPU time (``time.thread_time``), which stays meaningful
  when other jobs share the two cores (wall-clock figures then grow with the load average, recorded as
  ``load_avg_1min_*``).
- ``tracking_ms_median``: KLT + ICP per frame of the full HeadFusion tracker (production settings:
  128^3 TSDF, N_m = 1000, eta = 1.5), frames after the reconstruction joined the head model; thesis
  ~69 ms (60 KLT + 9 ICP). ``reconstruction_ms_median`` (and ``_p90``): TSDF fusion + surface-point
  extraction + head-model resampling on frames where it runs (marching cubes only on bias-correction
  frames, none in these 60); thesis ~250 ms. 3DMM fitting runs synchronously here so that its
  time does not leak into these (it is off the tracking thread in normal runs).
- ``icp_ms_median`` / ``open3d_icp_ms_median`` and ``icp_error_deg`` / ``open3d_icp_error_deg``: the
  3DMM subset (N_m = 1000) registered from the same perturbed poses (3°, 10 mm) to the same frames by our
  projective point-to-plane ICP and by ``o3d.pipelines.registration.registration_icp`` point-to-plane,
  both given the same source points (those facing the camera at the initial pose,
  ``icp_source_points_median``; Open3D has no visibility test); Open3D's target: the frame's face
  points (``icp_target_points_median``) with normals estimated beforehand, not timed; max
  correspondence distance 40 mm as our weights' cut. ``icp_15k_*``: the same with 15,000 source points
  drawn from 40,000 sampled on the mean face mesh.
- BLAS runs with one thread (threadpoolctl) for the whole benchmark. ``*_cpu_ms_median`` of the side by
  side comparisons are process CPU times (all threads, so Open3D's OpenMP workers count).
- ``tsdf_fuse_ms_median`` / ``open3d_tsdf_fuse_ms_median``: our eq. 3.10-3.13 fusion vs Open3D's
  ``UniformTSDFVolume.integrate`` (a 28 cm cube, 128^3, same truncation) on the same frames;
  ``marching_cubes_ms_median`` / ``surface_points_ms_median``: the full mesh vs the zero crossings the
  tracker samples, on the volume after 40 fusions.
- ``checks``: the speed conditions of the issue (wall-clock medians) as they came out in this run.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
__import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)
sys.path.insert(0, str(ROOT / "src"))

from nodgaze.geometry import (euler_to_rotation_matrix, relative_rotation_angle_deg,  # noqa: E402
                              rodrigues_to_rotation_matrix)
from nodgaze.headpose.depth import DepthMap, backproject  # noqa: E402
from nodgaze.headpose.facemodel import load_face_model  # noqa: E402
from nodgaze.headpose.icp import ICPConfig, icp_point_to_plane  # noqa: E402
from nodgaze.headpose.render import default_intrinsics, render_face_sequence  # noqa: E402
from nodgaze.headpose.tracker import build_tracker  # noqa: E402
from nodgaze.headpose.tsdf import TSDFVolume  # noqa: E402

W, H = 640, 480
N_FRAMES = int(os.environ.get("BENCH_HEADFUSION_FRAMES", "60"))
N_ICP = 20
N_DENSE = 15_000  # source points of the dense ICP case


def trajectory(n):
    s = np.linspace(0.0, 1.0, n)
    return [(euler_to_rotation_matrix(np.radians(25 * np.sin(2 * np.pi * x)), np.radians(10 * np.sin(4 * np.pi * x)),
                                      np.radians(5 * np.sin(2 * np.pi * x))),
             np.array([40 * np.sin(2 * np.pi * x), 10 * np.cos(2 * np.pi * x), 800.0])) for x in s]


def realistic_sequence():
    """The ``speech`` sequence of the synthetic RGB-D benchmark (``data=rgbd_synthetic``, seed 0, N_FRAMES
    frames): an out-of-model head (an SFM identity plus a displacement outside the SFM span, skull, hair,
    torso; ``nodgaze.synth.rgbd``) with Kinect-like depth that dlib finds. Generated once into
    data/cache/rgbd_synthetic (outside the timing)."""
    from nodgaze.core.paths import resolve_shared_dir
    from nodgaze.headpose.io.sequences import SyntheticSequences

    src = SyntheticSequences(root=str(ROOT / "data" / "cache"), scripts=["speech"], frames=N_FRAMES, seed=0)
    return src.load(str(resolve_shared_dir(None)))[0]


def bench_tracker(fm, seq, realistic: bool = False):
    """``realistic=False``: the tracker's own mean face, oracle landmarks (1 px noise), the 3DMM fit run
    synchronously and left out of the timed stages. ``realistic=True``: ``seq`` shows an out-of-model head,
    dlib finds the face and its landmarks, and the 3DMM fit runs in its background thread (the default)
    while the timed frames are tracked, so its CPU competes with them as in a real run."""
    cfg = ({"variant": "headfusion", "detector": "dlib", "fitting_synchronous": False} if realistic else
           {"variant": "headfusion", "detector": "oracle", "oracle_noise_px": 1.0, "fitting_synchronous": True})
    with build_tracker(cfg) as tr:
        res = tr.run(seq).frames
    err = [relative_rotation_angle_deg(r.R_cam_head, g) for r, g in zip(res, seq.gt_R) if r.tracked]
    # frames where the head model already holds reconstruction samples (mesh needs > 25 observations)
    late = [r for r in res[30:] if r.tracked]
    def med(keys, only_run=False):
        vals = [sum(r.timings_ms.get(k, 0.0) for k in keys) for r in late]
        vals = [v for v in vals if v > 0] if only_run else vals
        return float(np.median(vals)) if vals else float("nan")

    return {
        "tracking_ms_median": med(["klt", "icp"]),
        "klt_ms_median": med(["klt"]),
        "tracker_icp_ms_median": med(["icp"]),
        "reconstruction_ms_median": med(["reconstruction"], only_run=True),
        "reconstruction_ms_p90": float(np.percentile(rec, 90)) if (rec := [r.timings_ms.get("reconstruction", 0.0)
                                                                           for r in late]) and max(rec) > 0
        else float("nan"),
        # the same stages in this thread's CPU time: what they cost without the other processes
        "tracking_cpu_ms_median": med(["klt_cpu", "icp_cpu"]),
        "reconstruction_cpu_ms_median": med(["reconstruction_cpu"], only_run=True),
        "tracking_error_deg_mean": float(np.mean(err)),
        "tracked_frames": int(sum(r.tracked for r in res)),
        "timed_frames": len(late),
    }


def surface_samples(fm, n, rng):
    """``n`` points uniformly on the mean face mesh (area-weighted triangles, uniform barycentric
    coordinates) with interpolated vertex normals: the dense model of the 15k-point case."""
    V, T, Nv = fm.mean, fm.triangles, fm.normals()
    area = 0.5 * np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)
    tri = T[rng.choice(len(T), size=n, p=area / area.sum())]
    a, b = rng.random(n), rng.random(n)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    bary = np.stack([1 - a - b, a, b], axis=1)[:, :, None]
    P = np.sum(V[tri] * bary, axis=1)
    N = np.sum(Nv[tri] * bary, axis=1)
    return P, N / np.linalg.norm(N, axis=1, keepdims=True)


def bench_icp(fm, seq, P_all, N_all, n_source=None, key=""):
    """Our ICP and Open3D's ``registration_icp`` (point-to-plane) from the same perturbed poses (3°, 10 mm)
    on the same frames with the same source points: those of ``P_all`` facing the camera at the initial
    pose (Open3D has no visibility test; with all points its error is ~1°, back-facing points pull), or
    ``n_source`` of them drawn at random. Open3D's target: the frame's face points (z < 1.2 m) with
    normals estimated beforehand (not timed); max correspondence distance 40 mm as our weights' cut."""
    import open3d as o3d

    rng = np.random.default_rng(0)
    K = seq.frames[0].K
    rows = {k: [] for k in ("ours_ms", "o3d_ms", "ours_err", "o3d_err", "ours_mm", "o3d_mm", "ours_cpu", "o3d_cpu",
                            "n_source", "n_target")}
    for k in range(N_ICP):
        f = seq.frames[(k * 3) % len(seq)]
        R, t = seq.gt_R[f.index], seq.gt_t[f.index]
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        d = rng.normal(size=3)
        R0 = rodrigues_to_rotation_matrix(axis * np.radians(3.0)) @ R
        t0 = t + 10.0 * d / np.linalg.norm(d)
        front = np.flatnonzero(np.sum((P_all @ R0.T + t0) * (N_all @ R0.T), axis=1) < 0)
        if n_source is not None:
            front = rng.choice(front, size=min(n_source, len(front)), replace=False)
        P, N = P_all[front], N_all[front]
        dm = DepthMap(f.depth, K)
        a, c = time.perf_counter(), time.process_time()
        res = icp_point_to_plane(P, N, dm, R0, t0, ICPConfig(max_iterations=30))
        rows["ours_ms"].append((time.perf_counter() - a) * 1e3)
        rows["ours_cpu"].append((time.process_time() - c) * 1e3)
        rows["ours_err"].append(relative_rotation_angle_deg(res.R, R))
        rows["ours_mm"].append(np.linalg.norm(res.t - t))

        pts = backproject(f.depth, K).reshape(-1, 3)
        pts = pts[(pts[:, 2] > 0) & (pts[:, 2] < 1200)]  # the face only: generous to Open3D
        target = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts.astype(np.float64)))
        target.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=8.0, max_nn=20))
        target.orient_normals_towards_camera_location(np.zeros(3))
        source = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(P))
        source.normals = o3d.utility.Vector3dVector(N)
        T0 = np.eye(4)
        T0[:3, :3], T0[:3, 3] = R0, t0
        a, c = time.perf_counter(), time.process_time()
        reg = o3d.pipelines.registration.registration_icp(
            source, target, 40.0, T0, o3d.pipelines.registration.TransformationEstimationPointToPlane(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=30))
        rows["o3d_ms"].append((time.perf_counter() - a) * 1e3)
        rows["o3d_cpu"].append((time.process_time() - c) * 1e3)
        T = np.asarray(reg.transformation)
        rows["o3d_err"].append(relative_rotation_angle_deg(T[:3, :3], R))
        rows["o3d_mm"].append(np.linalg.norm(T[:3, 3] - t))
        rows["n_source"].append(len(P))
        rows["n_target"].append(len(pts))
    med = {k: float(np.median(v)) for k, v in rows.items()}
    return {
        f"icp{key}_ms_median": med["ours_ms"], f"open3d_icp{key}_ms_median": med["o3d_ms"],
        f"icp{key}_error_deg": med["ours_err"], f"open3d_icp{key}_error_deg": med["o3d_err"],
        f"icp{key}_error_mm": med["ours_mm"], f"open3d_icp{key}_error_mm": med["o3d_mm"],
        f"icp{key}_cpu_ms_median": med["ours_cpu"], f"open3d_icp{key}_cpu_ms_median": med["o3d_cpu"],
        f"icp{key}_speedup_vs_open3d": med["o3d_ms"] / med["ours_ms"],
        f"icp{key}_cases": N_ICP, f"icp{key}_source_points_median": int(med["n_source"]),
        f"icp{key}_model_points": int(len(P_all)), f"icp{key}_target_points_median": int(med["n_target"]),
    }


def bench_tsdf(seq):
    import open3d as o3d

    vol = TSDFVolume()
    K = seq.frames[0].K
    ours, theirs, mesh_ms, ours_cpu, theirs_cpu = [], [], [], [], []
    ov = o3d.pipelines.integration.UniformTSDFVolume(
        length=280.0, resolution=128, sdf_trunc=vol.cfg.tau_mm,
        color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor, origin=np.array([-140.0, -130.0, -250.0]))
    intr = o3d.camera.PinholeCameraIntrinsic(W, H, K[0, 0], K[1, 1], K[0, 2], K[1, 2])
    for f in seq.frames[:40]:
        R, t = seq.gt_R[f.index], seq.gt_t[f.index]
        a, c = time.perf_counter(), time.process_time()
        vol.fuse(f.depth, K, R, t)
        ours.append((time.perf_counter() - a) * 1e3)
        ours_cpu.append((time.process_time() - c) * 1e3)
        rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
            o3d.geometry.Image(np.ascontiguousarray(f.rgb)), o3d.geometry.Image(f.depth), depth_scale=1.0,
            depth_trunc=5000.0, convert_rgb_to_intensity=False)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t
        a, c = time.perf_counter(), time.process_time()
        ov.integrate(rgbd, intr, T)
        theirs.append((time.perf_counter() - a) * 1e3)
        theirs_cpu.append((time.process_time() - c) * 1e3)  # all threads (Open3D may use OpenMP)
    surf_ms = []
    for _ in range(5):
        a = time.perf_counter()
        vol.mesh()
        mesh_ms.append((time.perf_counter() - a) * 1e3)
        a = time.perf_counter()
        vol.surface_points()
        surf_ms.append((time.perf_counter() - a) * 1e3)
    return {"tsdf_fuse_ms_median": float(np.median(ours)), "open3d_tsdf_fuse_ms_median": float(np.median(theirs)),
            "tsdf_fuse_cpu_ms_median": float(np.median(ours_cpu)),
            "open3d_tsdf_fuse_cpu_ms_median": float(np.median(theirs_cpu)),
            "tsdf_fuse_ratio_vs_open3d": float(np.median(ours) / np.median(theirs)),
            "tsdf_voxels": int(np.prod(vol.res)), "open3d_tsdf_voxels": 128 ** 3,
            "marching_cubes_ms_median": float(np.median(mesh_ms)),
            "surface_points_ms_median": float(np.median(surf_ms))}


def main() -> int:
    # one BLAS thread: the tracker's matrices are small (6x6 to 9000x206), so threads only add
    # synchronisation, and on the 2-core machine the fitting thread wants the other core
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return _main()


def _main() -> int:
    t_start = time.perf_counter()
    fm = load_face_model()
    seq = render_face_sequence(fm, fm.mean, trajectory(N_FRAMES), default_intrinsics(W, H), W, H, name="bench")
    out = {"width": W, "height": H, "frames": N_FRAMES, "cpu_count": os.cpu_count(),
           "load_avg_1min_start": os.getloadavg()[0]}
    out.update(bench_tracker(fm, seq))
    # the realistic case: another head, dlib, the fit in its thread during the timed frames (both reported)
    seq_real = realistic_sequence()
    out.update({f"realistic_{k}": v for k, v in bench_tracker(fm, seq_real, realistic=True).items()})
    # the 3DMM subset of the head model (N_m = 1000) and a dense 15k-point model, same frames and poses
    out.update(bench_icp(fm, seq, fm.mean[fm.subset], fm.normals()[fm.subset]))
    P15, N15 = surface_samples(fm, 40_000, np.random.default_rng(1))
    out.update(bench_icp(fm, seq, P15, N15, n_source=N_DENSE, key="_15k"))
    out.update(bench_tsdf(seq))
    out["load_avg_1min_end"] = os.getloadavg()[0]
    # the "must show" conditions as measured in this run (wall clock: meaningful on an idle machine)
    out["checks"] = [
        check("tracking_ms_median", out["tracking_ms_median"], "<=", 10.0, "ms"),
        check("reconstruction_ms_median", out["reconstruction_ms_median"], "<=", 35.0, "ms"),
        check("realistic_tracking_ms_median", out["realistic_tracking_ms_median"], "<=", 10.0, "ms"),
        check("realistic_reconstruction_ms_median", out["realistic_reconstruction_ms_median"], "<=", 35.0, "ms"),
        *(c for k in ("", "_15k") for c in (
            check(f"icp{k}_speedup_vs_open3d", out[f"icp{k}_speedup_vs_open3d"], ">=", 1.0, "x"),
            check(f"icp{k}_error_over_open3d", out[f"icp{k}_error_deg"] / max(out[f"open3d_icp{k}_error_deg"], 1e-12),
                  "<=", 1.0, "x"))),
    ]
    out["targets"] = ("tracking_ms_median <= 10, reconstruction_ms_median <= 35 (thesis: 69 and 250); "
                      "icp[_15k]_ms_median <= open3d_icp[_15k]_ms_median at icp[_15k]_error_deg <= open3d_...")
    out["wall_s"] = time.perf_counter() - t_start
    path = ROOT / "outputs" / "bench" / "headfusion.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
