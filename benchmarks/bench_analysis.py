"""Analysis frame-loop speed of one participant: ``python analyze.py`` on one person of the embedded session
(300 frames, 640x480 RGB-D, 15 fps; generated once into data/cache, docs/analysis.md "Sessions"), with the
tracker's thesis schedule and the analysis's speed settings side by side in one run.

Writes outputs/bench/analysis.json:
- per variant (``thesis``: the state before the speed work — HeadFusion's model-update schedule of the
  thesis (fuse every frame for the first 300 reconstruction frames, then every 5th), frames read in the
  loop, eye corners detected all along; ``default``: the analysis's settings — the same schedule (a shorter
  one, ``headpose.schedule.fuse_all_until=60``, lost p2 of the session: docs/analysis.md "Speed"), frames
  decoded ahead in threads (``headpose.prefetch_frames``), eye-corner detection stopped once settled
  (``analysis.eye_corner_samples``); ``analysis.eye_corner_box=tracked`` — no face search — is an option, not
  the default: it cost gaze accuracy, docs/analysis.md "Speed"): ``fps`` (frames / wall time of the frame loop, as ``metrics.json``
  reports it), ``cpu_ms_per_frame`` (process CPU time of the frame loop, all threads, per frame: the work,
  whatever else runs on the machine), and the accuracy against the session's truth
  (``pose_mean_error_deg``, ``gaze_mean_error_deg``, ``nod_event_f1``);
- ``profile_top``: the 15 functions with the most cumulative time in the default run's frame loop
  (cProfile), the profile behind docs/analysis.md "Speed";
- ``checks``: ``frame_loop_fps >= 60`` frames/s (the issue's target, default run, wall clock), ``cpu_bound_fps
  >= 60`` (1000 / cpu_ms_per_frame: one idle core doing all the loop's threads' work in turn — on the shared
  machine the wall clock mostly measures the other jobs), and ``pose_error_increase_deg <= 0.3`` (default
  minus thesis: the speed settings may not cost head-pose accuracy).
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

THESIS = ["headpose.schedule.fuse_all_until=300", "headpose.schedule.fuse_every=5", "headpose.prefetch_frames=0",
          "analysis.eye_corner_samples=0", "analysis.eye_corner_box=detect"]
KEYS = ("frames", "fps", "wall_s", "frame_loop_cpu_s", "cpu_ms_per_frame", "tracked_ratio", "pose_mean_error_deg",
        "gaze_mean_error_deg", "nod_event_f1", "eye_corner_detections")


def _run(overrides: list[str], folder: Path, profile: bool):
    from hydra import compose, initialize_config_dir
    from omegaconf import open_dict

    from nodgaze.analysis.tasks import analyze_recording
    from nodgaze.core.results import ResultsWriter

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze", overrides=["analysis.progress=false", "analysis.video=false", *overrides])
    prof = cProfile.Profile() if profile else None
    with tempfile.TemporaryDirectory() as tmp, open_dict(cfg):
        cfg.input = str(folder / "p1")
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
    out["total_s"] = total
    return out, prof


def main() -> int:
    from hydra import compose, initialize_config_dir

    from nodgaze.analysis.session import ensure_embedded_session
    from nodgaze.configs import register_configs
    from nodgaze.synth.session import SessionConfig

    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze")
    # NODGAZE_BENCH_SESSION: an already generated session folder (the same recordings under an older cache key)
    folder = Path(os.environ["NODGAZE_BENCH_SESSION"]) if os.environ.get("NODGAZE_BENCH_SESSION") else \
        ensure_embedded_session(cfg.paths.cache_dir, cfg.paths.shared_dir, SessionConfig())
    out = {"input": str(folder / "p1"), "cpu_count": os.cpu_count(), "load_avg_1min_start": os.getloadavg()[0],
           "thesis_overrides": THESIS}
    out["thesis"], _ = _run(THESIS, folder, profile=False)
    out["default"], prof = _run([], folder, profile=True)
    out["load_avg_1min_end"] = os.getloadavg()[0]
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(25)
    out["profile_top"] = [ln.strip() for ln in s.getvalue().splitlines() if ln.strip()][:40]
    d, t = out["default"], out["thesis"]
    out.update({"frames": d["frames"], "fps": d["fps"], "wall_s": d["wall_s"], "tracked_ratio": d["tracked_ratio"]})
    # what one idle core would give: all the loop's CPU work (every thread) done one frame after another
    out["cpu_bound_fps"] = 1e3 / d["cpu_ms_per_frame"] if d["cpu_ms_per_frame"] else float("nan")
    out["speedup_cpu"] = t["cpu_ms_per_frame"] / d["cpu_ms_per_frame"]
    out["pose_error_increase_deg"] = d["pose_mean_error_deg"] - t["pose_mean_error_deg"]
    out["checks"] = [check("frame_loop_fps", d["fps"], ">=", 60.0, "frames/s"),
                     check("cpu_bound_fps", out["cpu_bound_fps"], ">=", 60.0, "frames/s"),
                     check("pose_error_increase_deg", out["pose_error_increase_deg"], "<=", 0.3, "deg")]
    out["targets"] = ("frame loop of one participant (tracking, landmark detection, eye crops, gaze) >= 60 frames/s; "
                      "the speed settings cost at most 0.3 deg of head-pose error")
    path = ROOT / "outputs" / "bench" / "analysis.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps({k: v for k, v in out.items() if k != "profile_top"}, indent=2))
    print("\n".join(out["profile_top"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
