"""The shared results writer and task runner: metrics.json contents, TensorBoard events, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.results import ResultsWriter, write_metrics_json
from nodgaze.core.runner import run_task


def test_metrics_json_is_flat_and_json_safe(tmp_path):
    p = tmp_path / "metrics.json"
    write_metrics_json(p, {"a": np.float32(1.5), "b": np.int64(3), "c": float("nan"), "d": "x", "e": True})
    write_metrics_json(p, {"f": 2})  # merged, not overwritten
    out = json.loads(p.read_text())
    assert out == {"a": 1.5, "b": 3, "c": None, "d": "x", "e": True, "f": 2}


def test_writer_puts_scalars_and_images_in_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    w = ResultsWriter(tmp_path)
    w.write_metrics({"val/x": 0.25})
    w.add_image("grid", np.zeros((8, 10, 3), np.uint8))
    w.close()
    acc = EventAccumulator(str(tmp_path / "tensorboard"))
    acc.Reload()
    assert acc.Scalars("val/x")[0].value == pytest.approx(0.25)
    assert "grid" in acc.Tags()["images"]


def test_runner_writes_metrics_and_turns_errors_into_one_line(tmp_path, capsys):
    cfg = OmegaConf.create({"seed": 1})
    out = run_task(cfg, lambda c, w: {"m": 2.0}, run_dir=tmp_path / "ok")
    assert json.loads((tmp_path / "ok" / "metrics.json").read_text())["m"] == 2.0 and out["m"] == 2.0

    def bad_file(c, w):
        w.write_metrics({"frames_done": 7})  # partial results survive the failure
        raise DataError(tmp_path / "x.csv", "missing column 'tz'", row=3)

    with pytest.raises(SystemExit) as e:
        run_task(cfg, bad_file, run_dir=tmp_path / "bad")
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "x.csv (row 3): missing column 'tz'" in err
    saved = json.loads((tmp_path / "bad" / "metrics.json").read_text())
    assert saved["frames_done"] == 7 and "missing column" in saved["error"]

    with pytest.raises(SystemExit):
        run_task(cfg, lambda c, w: (_ for _ in ()).throw(ConfigError("nod.m", "must be >= 1")), run_dir=tmp_path / "c")
    assert "config value 'nod.m': must be >= 1" in capsys.readouterr().err


def test_sigterm_keeps_partial_results_marked_incomplete(tmp_path):
    import os
    import signal

    def long_task(c, w):
        w.write_metrics({"frames_done": 12}, tensorboard=False)
        os.kill(os.getpid(), signal.SIGTERM)  # what a scheduler or `kill` sends mid-run
        raise AssertionError("not reached")

    previous = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as e:
        run_task(OmegaConf.create({"seed": 0}), long_task, run_dir=tmp_path / "killed")
    assert e.value.code == 130
    saved = json.loads((tmp_path / "killed" / "metrics.json").read_text())
    assert saved["frames_done"] == 12 and saved["complete"] is False and saved["interrupted"] is True
    assert saved["provenance/commit"] and saved["provenance/version"]
    assert signal.getsignal(signal.SIGTERM) == previous  # the handler is only ours while a task runs
    ok = run_task(OmegaConf.create({"seed": 0}), lambda c, w: {"m": 1.0}, run_dir=tmp_path / "killed")
    assert ok["complete"] is True and ok["m"] == 1.0


def test_a_sigterm_whose_exception_was_swallowed_still_stops_the_loop():
    """C code that clears errors can lose the handler's exception; check_interrupt raises it again."""
    import signal

    import pytest

    from nodgaze.core import signals

    previous = signals.install_sigterm()
    try:
        signals.check_interrupt()  # nothing pending: no-op
        try:
            signals._on_sigterm(signal.SIGTERM, None)
        except signals.Interrupted:
            pass  # what a C extension that clears the error does
        with pytest.raises(signals.Interrupted, match="signal 15"):
            signals.check_interrupt()
    finally:
        signals.restore_sigterm(previous)
    again = signals.install_sigterm()
    try:
        assert not signals._PENDING  # a new run starts clean
    finally:
        signals.restore_sigterm(again)
