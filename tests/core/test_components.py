"""The component store (:mod:`nodgaze.core.components`): keys from config + seed + code + data, reuse
across jobs, and two concurrent jobs of one key training it once (the second waits and reuses)."""

import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from nodgaze.core.components import ComponentStore, array_fingerprint, component_config


def _save(obj, folder):
    (Path(folder) / "value.json").write_text(json.dumps(obj))


def _load(folder):
    return json.loads((Path(folder) / "value.json").read_text())


def _job(root, run, log, delay=0.0):
    store = ComponentStore(root, run_dir=run)

    def train():
        with open(log, "a") as f:
            f.write(f"{run}\n")
        time.sleep(delay)
        return {"w": float(np.random.rand())}, {"trained_w": 1.0}  # seeded from the key: the same in every job

    obj, m, key = store.get("net", {"lr": 0.1, "seed": 0}, train, _save, _load, code=["core/components.py"],
                            data=[array_fingerprint(np.arange(5))])
    return obj, m, key, store.record


def _worker(args):
    return _job(*args)


def test_reuse_and_keys(tmp_path):
    log = tmp_path / "trained.log"
    a = _job(tmp_path / "store", "runA", log)
    b = _job(tmp_path / "store", "runB", log)
    assert a[3]["component_net"] == "trained" and b[3]["component_net"] == "reused"
    assert b[3]["component_net_from"] == "runA" and a[2] == b[2] and a[0] == b[0] and b[1] == {"trained_w": 1.0}
    assert log.read_text().split() == ["runA"]
    store = ComponentStore(tmp_path / "store")
    base = dict(code=["core/components.py"], data=[array_fingerprint(np.arange(5))])
    key = store.entry("net", {"lr": 0.1, "seed": 0}, **base).key
    assert key == a[2]
    assert store.entry("net", {"lr": 0.2, "seed": 0}, **base).key != key            # another rate
    assert store.entry("net", {"lr": 0.1, "seed": 1}, **base).key != key            # another seed
    assert store.entry("net", {"lr": 0.1, "seed": 0}, code=base["code"],
                       data=[array_fingerprint(np.arange(6))]).key != key           # other data
    assert store.entry("net", {"lr": 0.1, "seed": 0}, code=["core/cache.py"], data=base["data"]).key != key
    # the job's own folders and the data's location are not part of a key
    assert component_config({"cb": {"dirpath": "/run/1/ckpt", "monitor": "val"}, "root": "/a"}) == {"cb": {"monitor": "val"}}


def test_concurrent_jobs_train_once(tmp_path):
    log = tmp_path / "trained.log"
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        out = pool.map(_worker, [(tmp_path / "store", f"run{i}", log, 1.5) for i in range(2)])
    hows = sorted(r[3]["component_net"] for r in out)
    assert hows == ["reused", "trained"]
    assert len(log.read_text().split()) == 1
    assert out[0][0] == out[1][0]
    assert not list((tmp_path / "store" / "net").glob("*.tmp*"))


def test_disabled_store_trains_every_time(tmp_path):
    log = tmp_path / "trained.log"
    for run in ("a", "b"):
        store = ComponentStore(tmp_path / "store", enabled=False, run_dir=run)
        store.get("net", {"seed": 0}, lambda: (({"w": 1}), {}), _save, _load)
        with open(log, "a") as f:
            f.write(store.record["component_net"] + "\n")
    assert log.read_text().split() == ["trained", "trained"]
    assert not (tmp_path / "store").exists()
