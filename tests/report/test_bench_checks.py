"""benchmarks/run.py: the checks each benchmark writes are re-evaluated, summarised in one table, and a
missed target (here one set out of reach with --target) makes the command exit 1 naming the check."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

FAKE = '''
import json, sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _checks import check
out = {"speed": 123.0}
out["checks"] = [check("speed", out["speed"], ">=", 100, "/s"), check("latency_ms", 4.0, "<=", 10, "ms")]
p = Path(__file__).resolve().parents[1] / "outputs" / "bench" / "fake.json"
p.parent.mkdir(parents=True, exist_ok=True)
p.write_text(json.dumps(out))
'''


def _run(tmp_path, *args):
    b = tmp_path / "benchmarks"
    b.mkdir(exist_ok=True)
    for f in ("run.py", "_checks.py"):
        shutil.copy(ROOT / "benchmarks" / f, b / f)
    (b / "bench_fake.py").write_text(FAKE)
    return subprocess.run([sys.executable, str(b / "run.py"), *args], capture_output=True, text=True, timeout=120)


def test_all_checks_pass_and_one_summary_table(tmp_path):
    r = _run(tmp_path)
    assert r.returncode == 0, r.stderr
    assert "| fake | speed | 123 /s | >= 100 | pass |" in r.stdout and "2/2 checks passed" in r.stdout


def test_a_target_out_of_reach_fails_the_command_naming_the_check(tmp_path):
    r = _run(tmp_path, "--target", "fake.speed=1e9")
    assert r.returncode == 1
    assert "FAILED fake.speed: measured 123" in r.stderr and "**FAIL**" in r.stdout
    r = _run(tmp_path, "--target", "fake.nosuch=1")
    assert r.returncode == 1 and "no such check" in r.stderr
    r = _run(tmp_path, "--target", "fake.speed")
    assert r.returncode != 0 and "expected BENCH.CHECK=NUMBER" in r.stderr


def test_every_benchmark_writes_checks():
    for p in sorted((ROOT / "benchmarks").glob("bench_*.py")):
        text = p.read_text()
        assert ('out["checks"]' in text or '"checks": [' in text) and "check(" in text, p.name
