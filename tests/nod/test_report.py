"""nodgaze.nod.report: the Tab. 4.2-style table and Fig. 4.10 from an m sweep folder."""

from __future__ import annotations

import json

from nodgaze.nod.report import main, nod_table


def test_nod_table_from_fake_sweep(tmp_path):
    for i, m in enumerate([1, 3]):
        d = tmp_path / str(i)
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "overrides.yaml").write_text(f"- experiment=nod_synthetic\n- nod.m={m}\n")
        metrics = {f"{f}_{k}_{c}": 0.5 + 0.1 * i for f in ("baseline", "relrot", "relrot_axisdist")
                   for k in ("linear", "rbf") for c in ("event_precision", "event_recall", "event_f1",
                                                         "frame_precision", "frame_recall", "frame_f1")}
        (d / "metrics.json").write_text(json.dumps(metrics))
    text = nod_table(tmp_path)
    assert "| 3 | rbf | relrot_axisdist | 0.60 | 0.60 | 0.60 | 0.60 | 0.60 | 0.60 |" in text
    assert len(text.strip().splitlines()) == 2 + 2 * 6
    assert (tmp_path / "f_vs_m.png").stat().st_size > 1000 and (tmp_path / "summary.csv").exists()
    assert main([]) == 2
