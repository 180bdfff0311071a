"""Analysis frame-loop speed of one participant: ``python analyze.py`` on one person of the embedded session
(300 frames, 640x480 RGB-D, 15 fps; generated once into data/cache, docs/analysis.md "Sessions"), on
longer recordings made from it, and on the issue's own measurement, a 900-frame BIWI-format sequence (the
real fixture frame linked 900 times, :func:`nodgaze.headpose.io.biwi.link_repeated_frame`), with the
tracker's thesis schedule and the analysis's settings side by side in one run.

    .venv/bin/python benchmarks/run.py analysis     # ~4-5 min on an idle 2-core machine
    NODGAZE_BENCH_SESSION=<an already generated session folder> .venv/bin/python benchmarks/run.py analysis

Writes outputs/bench/analysis.json:
- per variant ``thesis`` (HeadFusion as in the thesis, every model update in the tracking thread, with the
  analysis's other speed settings off: frames read in the loop, eye corners detected all along in the loop,
  a face search for each) and ``default`` (the analysis's settings: frames decoded ahead in threads, the
  model update in its own thread, the eye-corner detections in a worker thread and stopped once settled;
  the annotated video on, written during the loop: ``analysis.video_mode=inline``), 300 frames each: ``fps``
  (frames / wall time of the frame loop, as ``metrics.json`` reports it: with the inline video, its drawing
  and encoding included; ``video_wall_s`` / ``video_cpu_ms_per_frame``: the frames still waiting, drawn after
  the loop; ``stage_cpu_ms["video"]``: its threads during the loop),
  ``cpu_ms_per_frame`` (process CPU time of the frame loop, all threads, per frame: the work, whatever
  else runs on the machine), ``stage_cpu_ms`` (CPU ms a frame of each stage, each measured with the CPU
  time of the thread that ran it: ``metrics.json``'s ``cpu_ms_per_frame/<stage>``) and the accuracy against
  the session's truth (``pose_mean_error_deg``, ``gaze_mean_error_deg``, ``nod_event_f1``);
- ``biwi900``: the 900-frame BIWI-format sequence, default settings with the video, the same keys, and
  ``fps_with_video`` = frames / (loop + the video's wall time after the loop);
- ``biwi_read_parts_ms``: the thread CPU ms of reading the BIWI fixture frame, part by part (``png``: the RGB
  image, ``depth_bin``: the run-length depth, ``registration``: depth -> RGB camera, ``frame``: all of it as
  a frame-reader thread does it; the pose files are read once, with the sequence) and the numpy references
  of the two compiled parts (``depth_bin_numpy``, ``registration_numpy``: the same arrays; docs/analysis.md
  "Speed"); medians of 5 x 20;
- ``steady``: the cost of a frame once the start-up work is done (every frame fused for the first 300
  reconstruction frames, the eye-corner detections until 60 were accepted): p1's frames played forward and
  back (a continuous motion, its truth re-indexed) for ``N1`` and ``N2`` frames, default settings;
  ``(CPU(N2) - CPU(N1)) / (N2 - N1)`` per stage and in all, its fps, the wall fps of the same
  difference, the loop thread's own share, and ``two_core_bound_fps`` = 1000 / max(loop thread, all
  threads / 2) — the most two idle cores could give (the loop's thread on one, the frame readers, the model
  update, the corner detections and the 3DMM fits beside it on both), a bound, not a measurement (also
  for the 300- and 900-frame runs);
- ``profile_top``: the 15 functions with the most cumulative time in the default run's frame loop
  (cProfile; the main thread only);
- ``hour_4_person``: the extrapolated end-to-end time of one hour of a 4-person session (labelled an
  extrapolation: start-up frames at the 300-frame run's CPU, the rest at the steady cost, four
  participants on this machine's cores);
- ``checks``: ``frame_loop_fps >= 60`` (the issue's target, default run, wall clock), ``biwi900_fps >= 60``
  (the issue's own measurement, wall clock), ``two_core_bound_fps >= 60``, ``biwi900_two_core_bound_fps >= 60``
  and ``steady_two_core_bound_fps >= 60`` (1000 / max(loop thread, process CPU / 2) of the default 300-frame
  run, the BIWI-format run and the steady state: the CPU-time form of the issue's "60 frames/s on this
  machine", which has two cores; robust to the other jobs' load, unlike the wall clock), and
  ``pose_error_increase_deg <= 0.3`` (default minus thesis). The one-core figures (``cpu_bound_fps`` = 1000 /
  process CPU ms, ``steady.cpu_fps``) stay in the output but are not checked: they ask 60 frames/s of ONE
  core, twice the issue's target. ``run.py`` exits 1 when a check misses.

The last lines printed are the fps lines (``FPS ...``), one per recording.
"""

from __future__ import annotations

import cProfile
import io
import json
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("PROJECT_ROOT", str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check  # noqa: E402  (benchmarks/_checks.py: the targets, checked by run.py)

from nodgaze.headpose.io.biwi import link_repeated_frame  # noqa: E402

THESIS = ["headpose.schedule.fuse_all_until=300", "headpose.schedule.fuse_every=5", "headpose.schedule.startup_fuse_every=1",
          "headpose.prefetch_frames=0",
          "headpose.reconstruction_thread=false", "analysis.eye_corner_samples=0", "analysis.eye_corner_box=detect",
          "analysis.eye_corner_thread=false"]
BIWI_FRAMES = 900  # the measurement: a 900-frame BIWI-format sequence
KEYS = ("frames", "fps", "wall_s", "frame_loop_cpu_s", "cpu_ms_per_frame", "tracked_ratio", "pose_mean_error_deg",
        "gaze_mean_error_deg", "nod_event_f1", "eye_corner_detections", "video_cpu_ms_per_frame", "video_wall_s",
        "main_thread_cpu_ms_per_frame", "reconstruction_thread", "video_mode", "video_inline_frames",
        "video_buffer_peak_mb", "video_max_lag_frames")
STEADY = (450, 1200)  # frames of the two forward-and-back recordings whose difference is the steady cost
HOUR_FRAMES = 54_000  # one hour at the session's 15 frames/s


def pingpong(src: Path, dst: Path, n: int) -> Path:
    """An RGB-D folder of ``n`` frames: ``src``'s frames played forward, back, forward... (linked, not
    copied), with its intrinsics and its truth pose re-indexed: a longer recording of the same continuous
    motion, cheap to make. Its gestures are not carried (the nod truth does not apply twice over)."""
    stems = sorted(q.stem for q in (src / "rgb").glob("*.png"))
    m = len(stems)
    order = [k % (2 * m - 2) for k in range(n)]
    order = [k if k < m else 2 * m - 2 - k for k in order]
    for sub in ("rgb", "depth"):
        (dst / sub).mkdir(parents=True, exist_ok=True)
        for i, k in enumerate(order):
            os.symlink((src / sub / f"{stems[k]}.png").resolve(), dst / sub / f"{i:06d}.png")
    (dst / "intrinsics.yaml").write_text((src / "intrinsics.yaml").read_text())
    fps = 15.0
    for line in (src / "intrinsics.yaml").read_text().splitlines():
        if line.startswith("fps:"):
            fps = float(line.split(":")[1])
    pose = sorted(src.glob("*.pose.csv"))
    if pose:
        lines = pose[0].read_text().splitlines()
        rows = {int(r.split(",", 1)[0]): r.split(",", 2)[2] for r in lines[1:] if r.strip()}
        out = [lines[0]] + [f"{i},{i / fps:.6f},{rows[k]}" for i, k in enumerate(order) if k in rows]
        (dst / f"{dst.name}.pose.csv").write_text("\n".join(out) + "\n")
    return dst


def _stages(m: dict) -> dict:
    return {k.split("/", 1)[1]: v for k, v in m.items() if k.startswith("cpu_ms_per_frame/")}


def _run(overrides: list[str], inp: Path, profile: bool):
    from hydra import compose, initialize_config_dir
    from omegaconf import open_dict

    from nodgaze.analysis.tasks import analyze_recording
    from nodgaze.core.results import ResultsWriter

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze", overrides=["analysis.progress=false", "analysis.video=false", *overrides])
    prof = cProfile.Profile() if profile else None
    with tempfile.TemporaryDirectory() as tmp, open_dict(cfg):
        cfg.input = str(inp)
        cfg.paths.output_dir = tmp
        writer = ResultsWriter(tmp, tensorboard=False)
        t0 = time.perf_counter()
        if prof:
            prof.enable()
        m = analyze_recording(cfg, writer)
        if prof:
            prof.disable()
        total = time.perf_counter() - t0
        writer.close()
    out = {k: m.get(k) for k in KEYS}
    out["stage_cpu_ms"] = _stages(m)
    out["total_s"] = total
    return out, prof


def _biwi_read_parts(seq_dir: Path, reps: int = 20, rounds: int = 5) -> dict:
    """Thread CPU ms of each part of reading one BIWI frame (the module docstring's ``biwi_read_parts_ms``),
    the parts interleaved round by round so that the machine's load falls on all of them alike."""
    from nodgaze.headpose.io import biwi
    from nodgaze.headpose.io.registration import register_depth, register_depth_reference

    cals = biwi._load_cals(seq_dir)
    (dc, rc), png, dep = cals, seq_dir / "frame_00003_rgb.png", seq_dir / "frame_00003_depth.bin"
    depth = biwi.read_biwi_depth(dep)
    parts = {"png": lambda: biwi._read_rgb(png), "depth_bin": lambda: biwi.read_biwi_depth(dep),
             "registration": lambda: register_depth(depth, dc.K, rc.K, rc.R, rc.t, (rc.height, rc.width)),
             "frame": lambda: biwi._frame(seq_dir, 3, 0, cals, with_pose=False),
             "depth_bin_numpy": lambda: biwi.read_biwi_depth_reference(dep),
             "registration_numpy": lambda: register_depth_reference(depth, dc.K, rc.K, rc.R, rc.t, (rc.height, rc.width))}
    times: dict = {k: [] for k in parts}
    for f in parts.values():
        f()  # compiled kernels loaded, files in the page cache
    for _ in range(rounds):
        for k, f in parts.items():
            c0 = time.thread_time()
            for _ in range(reps):
                f()
            times[k].append(1e3 * (time.thread_time() - c0) / reps)
    return {k: sorted(v)[len(v) // 2] for k, v in times.items()}


def _steady(folder: Path) -> dict:
    """The steady cost of a frame: two forward-and-back recordings of p1, the difference of their loops."""
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in STEADY:
            runs[n], _ = _run([], pingpong(folder / "p1", Path(tmp) / f"p1x{n}", n), profile=False)
    (n1, r1), (n2, r2) = sorted(runs.items())
    dn = n2 - n1
    cpu = 1e3 * (r2["frame_loop_cpu_s"] - r1["frame_loop_cpu_s"]) / dn
    wall = (r2["wall_s"] - r1["wall_s"]) / dn
    stages = {k: (r2["stage_cpu_ms"][k] * n2 - r1["stage_cpu_ms"][k] * n1) / dn for k in r2["stage_cpu_ms"]}
    main = (r2["main_thread_cpu_ms_per_frame"] * n2 - r1["main_thread_cpu_ms_per_frame"] * n1) / dn
    return {"frames": list(STEADY), "runs": {str(k): v for k, v in runs.items()}, "cpu_ms_per_frame": cpu,
            "cpu_fps": 1e3 / cpu if cpu > 0 else float("nan"), "wall_fps": 1.0 / wall if wall > 0 else float("nan"),
            "stage_cpu_ms": stages, "main_thread_cpu_ms_per_frame": main,
            "two_core_bound_fps": _two_core_bound(main, cpu)}


def _two_core_bound(main_ms: float, cpu_ms: float) -> float:
    """A bound, not a measurement: the frames/s two idle cores could give at most — the loop's thread runs
    frame after frame on one core, and all threads' work shares the two."""
    return 1e3 / max(main_ms, cpu_ms / 2.0) if cpu_ms and cpu_ms > 0 else float("nan")


def _hour(start: dict, steady: dict, cores: int) -> dict:
    """One hour of a 4-person session, extrapolated: per participant the first 300 frames at the 300-frame
    run's CPU per frame, the other frames at the steady cost, plus the setup and outputs outside the loop
    (models, nod detection, timeline: the 300-frame run's, not scaled up); with the video, every frame at
    the 300-frame run's video CPU per frame on top (the inline video's threads during the loop and its
    frames drawn after it). Four participants, ``min(4, cores)`` at once (analysis.session.jobs' default),
    CPU-bound."""
    video_wall = start.get("video_wall_s") or 0.0
    setup = max(start["total_s"] - start["wall_s"] - video_wall, 0.0)
    per = 300 * start["cpu_ms_per_frame"] / 1e3 + (HOUR_FRAMES - 300) * steady["cpu_ms_per_frame"] / 1e3 + setup
    video_ms = (start.get("video_cpu_ms_per_frame") or float("nan")) + start["stage_cpu_ms"].get("video", 0.0)
    video = HOUR_FRAMES * video_ms / 1e3
    at_once = max(min(4, cores), 1)
    return {"frames_per_participant": HOUR_FRAMES, "setup_s": setup, "cpu_s_per_participant": per,
            "video_cpu_s_per_participant": video, "participants_at_once": at_once,
            "hours": 4 * per / at_once / 3600.0, "hours_with_video": 4 * (per + video) / at_once / 3600.0,
            "how": "extrapolated, not run: 300 start-up frames at the 300-frame run's CPU per frame + 53,700 frames "
                   "at the steady cost + setup (+ 54,000 frames of video at its CPU per frame), x 4 participants "
                   "/ participants at once"}


def main() -> int:
    from hydra import compose, initialize_config_dir

    from nodgaze.analysis.session import ensure_embedded_session
    from nodgaze.configs import register_configs
    from nodgaze.synth.session import SessionConfig

    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze")
    # NODGAZE_BENCH_SESSION: an already generated session folder (the same recordings under an older cache key)
    if not os.environ.get("NODGAZE_BENCH_SESSION"):
        print("bench analysis: the embedded session of the current cache key (generated first if it is not in "
              "data/cache: minutes, not timed; NODGAZE_BENCH_SESSION=<a session folder> uses one already made)", flush=True)
    folder = Path(os.environ["NODGAZE_BENCH_SESSION"]) if os.environ.get("NODGAZE_BENCH_SESSION") else \
        ensure_embedded_session(cfg.paths.cache_dir, cfg.paths.shared_dir, SessionConfig())
    out = {"input": str(folder / "p1"), "cpu_count": os.cpu_count(), "load_avg_1min_start": os.getloadavg()[0],
           "thesis_overrides": THESIS}
    out["thesis"], _ = _run(THESIS, folder / "p1", profile=False)
    # with the annotated video (written during the loop, analysis.video_mode=inline: in the loop's fps)
    out["default"], prof = _run(["analysis.video=true"], folder / "p1", profile=True)
    with tempfile.TemporaryDirectory() as tmp:
        shared = Path(str(cfg.paths.shared_dir))
        biwi = link_repeated_frame(shared / "fixtures" / "biwi" / "hpdb" / "01", Path(tmp) / "01", BIWI_FRAMES)
        out["biwi900"], _ = _run(["analysis.video=true"], biwi, profile=False)
    out["biwi_read_parts_ms"] = _biwi_read_parts(shared / "fixtures" / "biwi" / "hpdb" / "01")
    b = out["biwi900"]
    b["fps_with_video"] = b["frames"] / (b["wall_s"] + (b.get("video_wall_s") or 0.0))
    b["cpu_bound_fps"] = 1e3 / b["cpu_ms_per_frame"] if b["cpu_ms_per_frame"] else float("nan")
    for r in (out["thesis"], out["default"], b):
        r["two_core_bound_fps"] = _two_core_bound(r["main_thread_cpu_ms_per_frame"], r["cpu_ms_per_frame"])
    out["steady"] = _steady(folder)
    out["load_avg_1min_end"] = os.getloadavg()[0]
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(25)
    out["profile_top"] = [ln.strip() for ln in s.getvalue().splitlines() if ln.strip()][:40]
    d, t, st = out["default"], out["thesis"], out["steady"]
    out.update({"frames": d["frames"], "fps": d["fps"], "wall_s": d["wall_s"], "tracked_ratio": d["tracked_ratio"]})
    # what one idle core would give: all the loop's CPU work (every thread) done one frame after another
    out["cpu_bound_fps"] = 1e3 / d["cpu_ms_per_frame"] if d["cpu_ms_per_frame"] else float("nan")
    out["speedup_cpu"] = t["cpu_ms_per_frame"] / d["cpu_ms_per_frame"]
    out["pose_error_increase_deg"] = d["pose_mean_error_deg"] - t["pose_mean_error_deg"]
    out["hour_4_person"] = _hour(d, st, os.cpu_count() or 1)
    # the "60 frames/s on this machine" is two cores: the CPU-time checks are the two-core bound (the
    # one-core figure, 1000 / CPU ms, is kept in the output as cpu_bound_fps / cpu_fps, not checked)
    out["checks"] = [check("frame_loop_fps", d["fps"], ">=", 60.0, "frames/s"),
                     check("biwi900_fps", b["fps"], ">=", 60.0, "frames/s"),
                     check("two_core_bound_fps", d["two_core_bound_fps"], ">=", 60.0, "frames/s"),
                     check("biwi900_two_core_bound_fps", b["two_core_bound_fps"], ">=", 60.0, "frames/s"),
                     check("steady_two_core_bound_fps", st["two_core_bound_fps"], ">=", 60.0, "frames/s"),
                     check("pose_error_increase_deg", out["pose_error_increase_deg"], "<=", 0.3, "deg")]
    out["targets"] = ("frame loop of one participant (tracking, landmark detection, eye crops, gaze, video writing) >= 60 frames/s; "
                      "the speed settings cost at most 0.3 deg of head-pose error")
    path = ROOT / "outputs" / "bench" / "analysis.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps({k: v for k, v in out.items() if k != "profile_top"}, indent=2))
    print("\n".join(out["profile_top"]))
    print("READ a BIWI frame, thread CPU ms: " + ", ".join(f"{k} {v:.2f}" for k, v in out["biwi_read_parts_ms"].items()))
    for name, r in (("session p1, 300 frames, thesis", t), ("session p1, 300 frames, default", d),
                    (f"BIWI-format, {BIWI_FRAMES} frames, default", b)):
        video = f", with the video {r['frames'] / (r['wall_s'] + r['video_wall_s']):.1f}" if r.get("video_wall_s") else ""
        print(f"FPS {name}: wall {r['fps']:.1f} frames/s{video}; CPU {r['cpu_ms_per_frame']:.1f} ms a frame "
              f"({1e3 / r['cpu_ms_per_frame']:.1f} frames/s CPU-bound); loop thread {r['main_thread_cpu_ms_per_frame']:.1f} ms; "
              f"two-core bound {r['two_core_bound_fps']:.1f} frames/s")
    print(f"FPS steady state ({STEADY[1]} - {STEADY[0]} frames): wall {st['wall_fps']:.1f} frames/s; CPU "
          f"{st['cpu_ms_per_frame']:.1f} ms a frame ({st['cpu_fps']:.1f} frames/s CPU-bound); loop thread "
          f"{st['main_thread_cpu_ms_per_frame']:.1f} ms; two-core bound {st['two_core_bound_fps']:.1f} frames/s")
    print(f"FPS load average (1 min) {out['load_avg_1min_start']:.1f} at the start, {out['load_avg_1min_end']:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
