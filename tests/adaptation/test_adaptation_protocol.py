"""The protocol runner: paired reference draws, skipped n, means over rounds and subjects, improved share."""

import numpy as np
import pytest

from nodgaze.adaptation.methods import Adapter
from nodgaze.adaptation.protocol import run_protocol
from nodgaze.core.samples import GazeSamples


class Offset(Adapter):
    def __init__(self, deg, log=None, min_refs=1):
        self.deg, self.log, self.min_references = deg, log, min_refs

    def fit(self, refs):
        if self.log is not None:
            self.log.append(tuple(np.round(refs.gaze[:, 1], 6)))
        return self

    def predict(self, s):
        return s.gaze + np.radians([0.0, self.deg]).astype(np.float32)


def _samples(per_subject=(20, 20, 20)):
    rng = np.random.default_rng(0)
    n = sum(per_subject)
    return GazeSamples(images=np.zeros((n, 4, 4), np.uint8), gaze=rng.uniform(-0.3, 0.3, (n, 2)) * [0, 1],
                       head=np.zeros((n, 2)), subject=np.repeat(np.arange(len(per_subject)), per_subject),
                       subject_names=[f"p{i}" for i in range(len(per_subject))])


def test_errors_skips_and_paired_draws():
    logs = {"a": [], "b": []}
    methods = {"a": lambda s: Offset(2.0, logs["a"]), "b": lambda s: Offset(3.0, logs["b"], min_refs=2)}
    res = run_protocol(_samples(), methods, ns=(1, 5), rounds=4, seed=0)
    assert res.mean("a", 1) == pytest.approx(2.0, abs=1e-3) and res.mean("b", 5) == pytest.approx(3.0, abs=1e-3)
    assert np.isnan(res.errors["b"][1]).all()  # n = 1 < min_references: "-" in Tab. 6.1
    assert "b_n1_deg" not in res.metrics() and "a_n5_deg" in res.metrics()
    assert logs["a"][1::2] == logs["b"]  # the same references for every method (n = 5 draws)
    assert len(set(logs["b"])) == len(logs["b"])  # new n = 5 draws every round and subject


def test_improved_share_counts_subjects_below_the_best_of_ftadap_and_diffnet():
    per_subject = {"redftadap": [1.0, 2.0, 3.0, 4.0], "ftadap": [2.0, 1.5, 3.5, 5.0], "diffnet": [1.5, 3.0, 2.5, 4.5]}
    s = _samples((15, 15, 15, 15))

    def make(name):
        class Per(Adapter):
            def fit(self, refs):
                self.subj = int(refs.subject[0])
                return self

            def predict(self, x):
                return x.gaze + np.radians([0.0, per_subject[name][self.subj]]).astype(np.float32)
        return lambda seed: Per()

    res = run_protocol(s, {k: make(k) for k in per_subject}, ns=(9,), rounds=2)
    assert res.improved_share(9) == pytest.approx(0.5)  # subjects 0 and 3
    np.testing.assert_allclose(res.per_subject("redftadap", 9), per_subject["redftadap"], atol=1e-3)
    assert len(res.rows()) == 12


def test_paired_statistics_use_the_same_subjects_and_rounds():
    from nodgaze.adaptation.protocol import ProtocolResult

    r = ProtocolResult(["a", "b", "c"], [9], 4)
    base = np.arange(12, dtype=float).reshape(3, 4) + 5.0
    r.errors = {"ftadap": {9: base}, "redftadap": {9: base - 0.5 + 0.1 * np.sin(np.arange(12)).reshape(3, 4)}}
    p = r.paired("redftadap", "ftadap", 9)
    assert p["num_pairs"] == 12 and p["share_lower"] == 1.0
    assert p["mean_diff_deg"] == pytest.approx(-0.5 + 0.1 * np.sin(np.arange(12)).mean())
    assert p["p_wilcoxon"] < 0.01
    m = r.paired_metrics()
    assert set(m) == {f"paired_redftadap_vs_ftadap_n9_{k}" for k in p}  # only the pairs that ran
    rows = r.round_rows()
    assert len(rows) == 24 and {x["round"] for x in rows} == {0, 1, 2, 3}
