"""``trainer=ddp`` for real: ``train.py`` with Lightning DDP on CPU, 2 processes, gloo backend.

The run is the project's mixed-batch gaze training (Baseline on mixed batches of real-like and synthetic
eyes; the synthetic pretraining stage is left out here, it runs on one device in each process) at a tiny size. Asserted: two ranks trained (DDPStrategy, gloo), each on its own
disjoint half of the real training samples every epoch (the mixed batches sharded by Lightning's
DistributedSamplerWrapper), each batch still half real half synthetic; the loss went down; one checkpoint
set written (rank 0); metrics.json written once, by rank 0, with the test error over *all* test samples
(gathered from both ranks).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

TINY = ["experiment=baseline_synthetic", "trainer=ddp_cpu", "data.source.num_subjects=4",
        "data.source.samples_per_subject=64", "data.val_subjects=1", "data.test_subjects=1",
        "data.synthetic.samples_per_subject=256", "data.batch_size=32", "trainer.max_epochs=3", "pretrain.epochs=0",
        "callbacks.rich_progress_bar=null", "callbacks.model_summary=null", "logger=csv"]


@pytest.mark.slow  # two training processes end to end (~35 s); the rank sharding below stays in the default suite
def test_ddp_two_cpu_processes_gloo(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, "train.py", *TINY, f"hydra.run.dir={run}", f"paths.cache_dir={tmp_path / 'cache'}",
           "+callbacks.probe._target_=ddp_probe.ShardProbe", f"+callbacks.probe.dirpath={run / 'probe'}"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT / "tests" / "core"), os.environ.get("PYTHONPATH")]))}
    env.pop("MASTER_PORT", None)
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    probes = [json.loads((run / "probe" / f"probe_{k}.json").read_text()) for k in (0, 1)]
    for k, p in enumerate(probes):
        assert (p["rank"], p["world_size"], p["strategy"]) == (k, 2, "DDPStrategy") and p["backend"] == "gloo"
        assert p["sampler"] == "DistributedSamplerWrapper"
    m = json.loads((run / "metrics.json").read_text())
    n_train = m["num_train_samples"]
    assert n_train == 2 * 64
    for epoch in ("0", "1", "2"):
        a, b = ({tuple(g) for batch in p["epochs"][epoch] for g in batch["real"]} for p in probes)
        assert len(a) == len(b) == n_train // 2 and not (a & b)  # disjoint halves of the real samples
        for p in probes:
            assert all(batch["n_real"] == batch["n_synthetic"] == 16 for batch in p["epochs"][epoch])
    # training reduced the loss (rank 0's epoch means)
    losses = probes[0]["losses"]
    assert len(losses) == 3 and losses[-1] < losses[0]
    # one writer: rank 0's metrics.json; rank 1 kept its own in a hidden folder
    assert m["complete"] is True and (run / ".rank1" / "metrics.json").is_file()
    assert (m["trainer/world_size"], m["trainer/strategy"]) == (2, "DDPStrategy")
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["best.ckpt", "last.ckpt"]
    assert math.isfinite(m["test/angular_error_deg"]) and 0 < m["test/angular_error_deg"] < 60
    assert m["test/num_samples"] == m["num_test_samples"] == 64  # gathered over both ranks' shards


def _gaze_samples(n_subjects=4, per=24, seed=0, landmarks=False):
    import numpy as np

    from nodgaze.core.samples import GazeSamples

    rng = np.random.default_rng(seed)
    n = n_subjects * per
    return GazeSamples(images=rng.integers(0, 255, (n, 36, 60), dtype=np.uint8), gaze=rng.uniform(-0.4, 0.4, (n, 2)),
                       head=np.zeros((n, 2)), subject=np.repeat(np.arange(n_subjects), per),
                       landmarks=rng.uniform(10, 40, (n, 17, 2)) if landmarks else None)


def test_lightning_shards_both_train_loaders_by_rank():
    """In-process: the sampler Lightning puts into each rank's train loader (its own
    ``_get_distributed_sampler``) splits the epoch into disjoint halves — the plain shuffled loader and the
    mixed batches alike (each mixed batch stays m real + m synthetic)."""
    from lightning.pytorch.trainer.connectors.data_connector import _get_distributed_sampler
    from lightning.pytorch.utilities.data import _update_dataloader

    from nodgaze.data.datamodule import GazeDataModule

    for mixed in (False, True):
        dm = GazeDataModule(source=_gaze_samples, val_subjects=1, test_subjects=1, batch_size=8,
                            synthetic=(lambda: _gaze_samples(1, 40, 1, landmarks=True)) if mixed else None, mix_m=4)
        dm.setup()
        n_real = len(dm.splits["train"])
        seen = []
        for rank in (0, 1):
            loader = dm.train_dataloader()
            sampler = _get_distributed_sampler(loader, shuffle=True, overfit_batches=0, num_replicas=2, rank=rank)
            sampler.set_epoch(3)
            ranked = _update_dataloader(loader, sampler)
            real = set()
            for b in ranked:
                g = b["gaze"][b["has_gaze"]] if mixed else b["gaze"]
                real |= {tuple(round(v, 6) for v in row) for row in g.tolist()}
                if mixed:
                    assert int(b["has_gaze"].sum()) == int((~b["has_gaze"]).sum()) == 4
            seen.append(real)
        assert not (seen[0] & seen[1]), mixed
        assert len(seen[0] | seen[1]) >= n_real - 8  # all real samples but the last incomplete batch
