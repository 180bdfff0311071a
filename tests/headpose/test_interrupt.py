"""A tracking run killed mid-sequence keeps every frame done so far; a rerun completes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
N = 6  # frames to wait for before the kill


def _rows(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except OSError:
        return 0


@pytest.mark.slow  # a real evaluate.py killed mid-sequence (~39 s); tests/core/test_results.py's SIGTERM test stays in the default suite
def test_sigterm_mid_sequence_keeps_the_frames_done(tmp_path):
    run, cache = tmp_path / "run", tmp_path / "cache"
    cmd = [sys.executable, "evaluate.py", "experiment=headfusion_synthetic", f"data.root={cache}", "data.frames=120",
           "data.max_frames=120", "data.width=320", "data.height=240", "data.scripts=[speech]", "task.flush_every=1",
           "headpose.detector=oracle", "task.video=false", f"hydra.run.dir={run}"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pose = run / "00_speech.pose.csv"
    deadline = time.monotonic() + 400
    while _rows(pose) < N and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted:\n" + proc.stdout.read()[-3000:]
    os.kill(proc.pid, signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out[-3000:]
    m = json.loads((run / "metrics.json").read_text())
    done = m["00_speech/frames_done"]
    assert m["complete"] is False and m["interrupted"] is True and N <= done < 120
    assert _rows(pose) == done  # every frame done is in the pose CSV, nothing more
    assert "mean_error_deg" not in m
    # the rerun (same folder) completes and replaces the partial results
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    m = json.loads((run / "metrics.json").read_text())
    assert m["complete"] is True and m["frames"] == 120 and m["00_speech/frames_done"] == 120 and _rows(pose) == 120
