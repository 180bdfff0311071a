"""Sweeps through the Hydra launchers (conf/hydra/launcher/), then one report over them (docs/scaling.md).

A nod leave-one-person-out evaluation split into one job per fold (``nod.fold=0,1``) runs with the joblib
launcher, two jobs at once; both job folders hold complete metrics, each fold held out its own person, and
``nodgaze.report`` averages the folds. The HeadFusion selector ``data.sequence_index`` picks one sequence.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from nodgaze.core.errors import ConfigError
from nodgaze.report import report

ROOT = Path(__file__).resolve().parents[2]
NOD_TINY = ["experiment=nod_synthetic", "nod.generator.n_persons=3", "nod.generator.duration_s=40",
            "nod.viewpoint_angles=[]", "nod.feature_sets=[relrot_axisdist]", "nod.kernels=[rbf]",
            "nod.grid.rbf.C=[1.0]", "nod.grid.rbf.gamma=[0.01]", "nod.max_pos=300", "nod.cv=3",
            "nod.shake=false", "nod.online=false", "nod.plots=false"]


def _sweep(tmp_path, launcher_args, folds="0,1"):
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, "evaluate.py", "-m", *NOD_TINY, f"nod.fold={folds}", *launcher_args,
           f"hydra.sweep.dir={sweep}", f"paths.cache_dir={tmp_path / 'cache'}"]
    # both jobs build the same conversations cache at once: core.cache stages and renames, one copy wins
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return sweep, r


def test_joblib_sweep_over_nod_folds_then_report(tmp_path):
    sweep, r = _sweep(tmp_path, ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"])
    assert "Joblib.Parallel(n_jobs=2" in r.stdout + r.stderr  # Hydra's joblib launcher ran the jobs
    ms = [json.loads((sweep / str(n) / "metrics.json").read_text()) for n in (0, 1)]
    assert [m["complete"] for m in ms] == [True, True] and [m["fold"] for m in ms] == [0, 1]
    assert [m["n_folds"] for m in ms] == [1, 1] and ms[0]["held_out_person"] != ms[1]["held_out_person"]
    f1 = [m["relrot_axisdist_rbf_event_f1"] for m in ms]
    t = report(sweep, metrics=["relrot_axisdist_rbf_event_f1"])
    assert t.averaged_keys == ["nod.fold"] and len(t.groups) == 1 and t.groups[0]["n_runs"] == 2
    assert t.groups[0]["relrot_axisdist_rbf_event_f1"] == pytest.approx(sum(f1) / 2)
    assert t.groups[0]["relrot_axisdist_rbf_event_f1_std"] == pytest.approx(abs(f1[0] - f1[1]) / 2)
    rows = list(csv.DictReader((sweep / "report" / "report.csv").open()))
    assert sorted(r["nod.fold"] for r in rows if r["kind"] == "run") == ["0", "1"]


def test_fold_out_of_range_is_a_config_error(compose_cfg, tmp_path):
    from nodgaze.core.runner import run_task

    cfg = compose_cfg("evaluate", [*NOD_TINY, "nod.fold=5", f"paths.cache_dir={tmp_path / 'cache'}"])
    with pytest.raises(SystemExit) as e:
        run_task(cfg, cfg.task.fn, run_dir=tmp_path / "run")
    assert e.value.code == 2
    assert "nod.fold" in json.loads((tmp_path / "run" / "metrics.json").read_text())["error"]


def test_sequence_index_picks_one_sequence(tmp_path):
    from nodgaze.headpose.io.sequences import RGBDFolderSequences, sequence_dirs

    for name in ("b_clip", "a_clip", "c_clip"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "intrinsics.yaml").write_text("fx: 1\n")
    src = RGBDFolderSequences(root=str(tmp_path), sequence_index=1)
    assert [d.name for d in src.pick(sequence_dirs(tmp_path, src.marker))] == ["b_clip"]
    with pytest.raises(ConfigError, match="data.sequence_index"):
        RGBDFolderSequences(root=str(tmp_path), sequence_index=3).pick(sequence_dirs(tmp_path, src.marker))


def test_launcher_configs_compose(compose_cfg):
    """The SLURM launcher config resolves with its cluster fields (the plugin validates the keys)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from nodgaze.configs import register_configs

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for name in ("joblib", "slurm", "submitit_slurm", "submitit_local"):
            cfg = compose("train", [f"hydra/launcher={name}", "hydra.launcher.timeout_min=30"] if name != "joblib"
                          else ["hydra/launcher=joblib"], return_hydra_config=True)
            la = cfg.hydra.launcher
            assert la._target_.endswith({"joblib": "JoblibLauncher", "slurm": "SlurmLauncher", "submitit_slurm": "SlurmLauncher",
                                         "submitit_local": "LocalLauncher"}[name])
            if name == "slurm":
                assert la.timeout_min == 30 and la.gpus_per_node == 1 and la.tasks_per_node == 1
                assert "partition" in la and str(la.submitit_folder).endswith("/.submitit/%j")
    GlobalHydra.instance().clear()


def test_a_parallel_job_finishing_second_keeps_the_first_cache_entry(tmp_path):
    """Two sweep jobs build the same cache entry at once: the one finishing second must not delete the
    finished entry the first is already reading (the joblib sweep above failed that way:
    'p01.gestures.csv: missing')."""
    from nodgaze.core.cache import CacheEntry

    a, b = (CacheEntry(tmp_path, "demo", {"n": 1}) for _ in range(2))
    with a.build() as tmp:
        (tmp / "x.txt").write_text("first")
    handle = (a.folder / "x.txt").open()  # job A reads its entry
    with b.build() as tmp:  # job B, which started before A finished, now finishes
        (tmp / "x.txt").write_text("second")
    assert (a.folder / "x.txt").read_text() == "first" and a.verify() is None
    assert handle.read() == "first"
    handle.close()
    assert not list(tmp_path.glob("demo/*.tmp*"))  # B's staging folder is gone
    # a stale entry (a file changed) is still replaced by a rebuild
    (a.folder / "x.txt").write_text("stale!")
    with b.build() as tmp:
        (tmp / "x.txt").write_text("rebuilt")
    assert (a.folder / "x.txt").read_text() == "rebuilt"
