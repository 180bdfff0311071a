"""Analysis frame-loop speed of one participant: ``python analyze.py`` on one person of the embedded session
(300 frames, 640x480 RGB-D, 15 fps; generated once into data/cache, docs/analysis.md "Sessions").

Writes outputs/bench/analysis.json:
- ``fps``: frames / wall time of the frame loop (tracking with dlib detections where it runs, eye crops,
  gaze in batches) as ``metrics.json`` reports it; ``total_s`` the whole command in process (models,
  nod detection, timeline, video);
- ``profile_top``: the 15 functions with the most cumulative time in the frame loop (cProfile), the
  profile behind docs/analysis.md "Speed";
- ``checks``: ``frame_loop_fps >= 60`` frames/s (the issue's target) as measured in this run, with the load average
  (on the shared machine the wall clock mostly measures the other jobs).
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


def main() -> int:
    from hydra import compose, initialize_config_dir
    from omegaconf import open_dict

    from nodgaze.configs import register_configs
    from nodgaze.core.results import ResultsWriter

    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="analyze", overrides=["analysis.progress=false", "analysis.video=false"])
    from nodgaze.analysis.session import ensure_embedded_session
    from nodgaze.synth.session import SessionConfig

    folder = ensure_embedded_session(cfg.paths.cache_dir, cfg.paths.shared_dir, SessionConfig())
    out = {"input": str(folder / "p1"), "cpu_count": os.cpu_count(), "load_avg_1min_start": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp, open_dict(cfg):
        cfg.input = str(folder / "p1")
        cfg.paths.output_dir = tmp
        from nodgaze.analysis.tasks import analyze_recording

        writer = ResultsWriter(tmp, tensorboard=False)
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        m = analyze_recording(cfg, writer)
        prof.disable()
        out["total_s"] = time.perf_counter() - t0
        writer.close()
    s = io.StringIO()
    st = pstats.Stats(prof, stream=s).sort_stats("cumulative")
    st.print_stats(25)
    out["profile_top"] = [ln.strip() for ln in s.getvalue().splitlines() if ln.strip()][:40]
    out.update({"frames": m["frames"], "fps": m["fps"], "wall_s": m["wall_s"], "tracked_ratio": m["tracked_ratio"],
                "load_avg_1min_end": os.getloadavg()[0]})
    out["checks"] = [check("frame_loop_fps", m["fps"], ">=", 60.0, "frames/s")]
    out["targets"] = "frame loop of one participant (tracking, landmark detection, eye crops, gaze) >= 60 frames/s"
    path = ROOT / "outputs" / "bench" / "analysis.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(json.dumps({k: v for k, v in out.items() if k != "profile_top"}, indent=2))
    print("\n".join(out["profile_top"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
