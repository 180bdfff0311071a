"""Factor ablation of a saved nod model on a generator setting: which shift of the setting costs the
event F (docs/nod.md, "Why the first shipped model missed 0.75").

``python -m nodgaze.nod.factors [--model M.skops] [--setting test_mix] [--seeds 1000 4242]`` generates the
setting's persons once as they are and once per *factor* with one generator axis put back to the training
range (tracker noise, translation jitter, lost stretches, camera yaw, frame rate), detects with the model
(no training) and prints event F / P / R (overlap 0.1, eq. 4.12), the recall of obvious and of subtle nods
separately, and the event F with the thesis's decoder (§4.4.3: margin > 0, runs >= 7 frames) instead of the
model's tuned one. Only use it on draws that are not a final test (it looks at the data).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from nodgaze.core.errors import DataError

from nodgaze.nod.decoding import Decoder

from nodgaze.nod.metrics import event_counts, mask_to_intervals, prf_from_counts

from nodgaze.nod.model_io import load_model, shipped_model_path

from nodgaze.synth.motion import generate_dataset

from nodgaze.synth.motion.settings import setting_config

__all__ = ["FACTORS", "factor_table", "main"]

FACTORS: dict[str, dict] = {
    "as_is": {},
    "noise_headfusion": {"noise": "headfusion"},
    "trans_jitter_0.3mm": {"noise": {"trans_jitter_mm": 0.3}},
    "no_lost_stretches": {"noise": {"lost_per_min": 0.0}},
    "front_view": {"view_yaw_deg": (-35.0, 35.0), "view_yaw_mirror": False},
    "fps30": {"fps": 30.0},
}


def factor_table(model, setting: str = "test_mix", seeds=(1000, 4242), n_persons: int = 8,
                 duration_s: float = 120.0) -> list[dict]:
    """One row per (seed, factor): event F/P/R, recall of obvious / subtle nods, F with the thesis decoder."""
    rows = []
    for seed in seeds:
        for name, p in FACTORS.items():
            p = dict(p)
            nz = p.pop("noise", None)
            if isinstance(nz, dict):
                p["noise"] = nz
                nz = None
            ds = generate_dataset(n_persons, setting_config(setting, duration_s=duration_s, noise=nz, params=p), seed)
            c = {k: np.zeros(4, dtype=np.int64) for k in ("all", "obvious", "subtle", "thesis")}
            for d in ds:
                dd = [(g.start_frame, g.end_frame) for g in model.detect(d.pose) if g.label == "nod"]
                for k in ("all", "obvious", "subtle"):
                    gt = [(g.start_frame, g.end_frame) for g in d.gestures
                          if g.label == "nod" and (k == "all" or g.strength == k)]
                    c[k] += np.asarray(event_counts(gt, dd, 0.1))
                b = model.bank(d.pose)
                lab = Decoder(1, 0.0, 0.0, model.min_len).decode(model.margins(d.pose, b), b.rate_ratio)
                gt = [(g.start_frame, g.end_frame) for g in d.gestures if g.label == "nod"]
                c["thesis"] += np.asarray(event_counts(gt, mask_to_intervals(lab == 1), 0.1))
            e, t = prf_from_counts(*c["all"]), prf_from_counts(*c["thesis"])
            rows.append({"seed": seed, "factor": name, "event_f1": e.f1, "event_precision": e.precision,
                         "event_recall": e.recall, "n_nods": e.n_true,
                         "recall_obvious": prf_from_counts(*c["obvious"]).recall,
                         "recall_subtle": prf_from_counts(*c["subtle"]).recall, "thesis_decoder_event_f1": t.f1})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m nodgaze.nod.factors", description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="model file (.skops); default: the shipped one")
    ap.add_argument("--setting", default="test_mix")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1000, 4242])
    a = ap.parse_args(argv)
    try:
        model = load_model(a.model or shipped_model_path())
    except DataError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print("| seed | factor | event F | P | R | recall obvious | recall subtle | thesis decoder F | nods |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in factor_table(model, a.setting, a.seeds):
        print(f"| {r['seed']} | {r['factor']} | {r['event_f1']:.3f} | {r['event_precision']:.2f} | {r['event_recall']:.2f} | "
              f"{r['recall_obvious']:.2f} | {r['recall_subtle']:.2f} | {r['thesis_decoder_event_f1']:.3f} | {r['n_nods']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
