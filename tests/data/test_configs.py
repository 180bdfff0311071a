"""The data configs as Hydra composes them: protocols, cross-source test splits, mixed batches."""

from __future__ import annotations

import numpy as np
from writers import write_eyediap_session, write_mpiigaze, write_utmultiview

from nodgaze.core.training import instantiate


def _dm(compose_cfg, tmp_path, name, root, extra=()):
    cfg = compose_cfg("train", [f"data={name}", f"data.root={root}", f"data.source.cache_dir={tmp_path / 'cache'}",
                                *extra])
    from omegaconf import OmegaConf

    OmegaConf.resolve(cfg)
    dm = instantiate(cfg.data, "data")
    dm.setup()
    return dm


def test_utmultiview_3fold_trains_on_synth_tests_on_test(compose_cfg, tmp_path):
    people = [f"s{i:02d}" for i in range(6)]
    write_utmultiview(tmp_path / "ut", people=people, folder="synth", groups=1, rows=2)
    write_utmultiview(tmp_path / "ut", people=people, folder="test", groups=1, rows=1)
    dm = _dm(compose_cfg, tmp_path, "utmultiview", tmp_path / "ut",
             ["data.fold=1", f"data.test_source.cache_dir={tmp_path / 'cache'}"])
    assert dm.split_subject_names["test"] == ["s02", "s03"]
    assert len(dm.splits["test"]) == 2 * 2 * 1 and len(dm.splits["train"]) + len(dm.splits["val"]) == 4 * 2 * 2


def test_eyediap_person_independent_cross_session(compose_cfg, tmp_path):
    for p in (1, 2, 3):
        write_eyediap_session(tmp_path / "ed", f"{p}_A_CS_S", frames=16)
    write_eyediap_session(tmp_path / "ed", "2_A_CS_M", frames=31)
    dm = _dm(compose_cfg, tmp_path, "eyediap", tmp_path / "ed",
             ["data.fold=1", f"data.test_source.cache_dir={tmp_path / 'cache'}"])
    # test person p02 in SP-CS (frames 0, 15) and MP-CS (frames 0, 15, 30), both eyes
    assert dm.split_subject_names["test"] == ["p02"] and len(dm.splits["test"]) == 2 * (2 + 3)
    assert len(dm.splits["train"]) + len(dm.splits["val"]) == 2 * 2 * 2


def test_mpiigaze_mixed_batches_from_config(compose_cfg, tmp_path):
    write_mpiigaze(tmp_path / "m", people=("p00", "p01", "p02"))
    dm = _dm(compose_cfg, tmp_path, "mpiigaze", tmp_path / "m",
             ["data.mix=true", "data.mix_m=4", "data.synthetic.samples_per_subject=6",
              f"data.synthetic.cache_dir={tmp_path / 'syn'}", "data.refine=histeq"])
    b = next(iter(dm.train_dataloader()))
    assert b["image"].shape[0] == 8
    assert b["has_gaze"].tolist() == [True] * 4 + [False] * 4
    assert b["has_landmarks"].tolist() == [False] * 4 + [True] * 4
    assert np.isfinite(b["landmarks"][4:].numpy()).all()
    syn = dm.synthetic_samples.images
    assert syn.min() == 0 and syn.max() == 255  # histogram-equalised
