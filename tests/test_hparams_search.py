"""hparams_search=... runs Hydra's Optuna sweeper (lightning-hydra-template style): each trial a job of the
multirun folder, its metric returned by the entry point, the best trial in optimization_results.yaml."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from nodgaze.configs import compose
from nodgaze.core.config import validate_config

ROOT = Path(__file__).resolve().parents[1]


def _search_space(name: str) -> dict:
    """``{key: (low, high)}`` of an hparams_search file's ``interval(...)`` parameters."""
    params = OmegaConf.load(ROOT / "conf" / "hparams_search" / f"{name}.yaml").hydra.sweeper.params
    out = {}
    for k, v in params.items():
        inner = str(v).split("interval(", 1)[1].split(")", 1)[0]
        out[str(k)] = tuple(float(x) for x in inner.split(","))
    return out


@pytest.mark.parametrize("name,experiment", [("adaptation_lr", "redftadap_synthetic"),
                                             ("headfusion_eta", "headfusion_synthetic")])
def test_the_search_space_is_made_of_valid_config_keys(name, experiment):
    """Both ends of every interval are values the config check accepts, and the searched metric is a
    validation metric (the test subjects / reported sequences never steer the search)."""
    cfg = compose("evaluate", [f"experiment={experiment}", f"hparams_search={name}"])
    assert cfg.optimized_metric in ("val/adapted_error_deg", "mean_error_deg")
    if name == "adaptation_lr":
        assert cfg.adaptation.protocol_split == "val" and cfg.adaptation.ftadap.lr_select is None
    else:
        assert cfg.data.seed == 1000 and cfg.seed != 1000  # validation sequences: not the reported seeds
    for key, ends in _search_space(name).items():
        for v in ends:
            validate_config(compose("evaluate", [f"experiment={experiment}", f"hparams_search={name}", f"{key}={v}"]))


def test_headfusion_eta_search_runs_optuna_and_reports_the_best_trial(tmp_path):
    """Two TPE trials on a 6-frame validation sequence: two different eta values inside the interval, each
    trial's metrics.json records its eta, and the reported best is the smaller of the two measured errors."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "-m", "experiment=headfusion_synthetic",
           "hparams_search=headfusion_eta", "hydra.sweeper.n_trials=2", "hydra.sweeper.sampler.n_startup_trials=2",
           "data.frames=6", "data.sequence_index=0", "task.video=false", f"hydra.sweep.dir={tmp_path}"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "validated against ConfigStore schema" not in out.stderr
    lo, hi = _search_space("headfusion_eta")["headpose.eta"]
    trials = {}
    for job in sorted(p for p in tmp_path.iterdir() if p.is_dir()):
        m = json.loads((job / "metrics.json").read_text())
        assert m["complete"] is True
        eta = float(m["provenance/overrides"].split("headpose.eta=")[1].split()[0])
        assert lo <= eta <= hi
        trials[eta] = m["mean_error_deg"]
    assert len(trials) == 2
    best = OmegaConf.load(tmp_path / "optimization_results.yaml")
    assert best.best_value == pytest.approx(min(trials.values()))
    assert trials[best.best_params["headpose.eta"]] == pytest.approx(best.best_value)


@pytest.mark.slow
def test_adaptation_lr_search_at_full_size(tmp_path):
    """The adaptation search as documented (16 trials on the validation subjects)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "-m", "experiment=redftadap_synthetic",
           "hparams_search=adaptation_lr", f"hydra.sweep.dir={tmp_path}"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    best = OmegaConf.load(tmp_path / "optimization_results.yaml")
    errors = [json.loads((p / "metrics.json").read_text())["val/adapted_error_deg"]
              for p in tmp_path.iterdir() if p.is_dir()]
    assert best.best_value == pytest.approx(min(errors))
