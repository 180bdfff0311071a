"""The fuzz property itself can fail: raw exceptions, errors that do not name the file, bad data, slow
readers and large allocations are all reported (so a green fuzz run means something)."""

from __future__ import annotations

import time

import numpy as np
import pytest

import mutators
import targets
from nodgaze.core.errors import DataError


def _target(read, check=lambda r, f: None):
    return targets.Target("selftest", "selftest", lambda: [{"a.txt": b"1 2 3\n4 5 6\n"}], {"a.txt": "text"},
                          read, check)


def _case():
    return targets.Case("selftest", 0, {"a.txt": b"1 2 3\n4 5 6\n"}, [("a.txt", "none")])


def test_a_raw_exception_is_a_failure_and_the_input_is_saved():
    def read(d):
        return int((d / "a.txt").read_text())  # ValueError

    with pytest.raises(targets.FuzzFailure, match="raw ValueError") as e:
        targets.run_case(_target(read), _case())
    saved = str(e.value).split("input saved to ")[1].strip()
    assert (targets.Path(saved) / "input" / "a.txt").read_bytes() == b"1 2 3\n4 5 6\n"


def test_a_data_error_must_name_the_input_file():
    def read(d):
        raise DataError("somewhere_else.txt", "bad")

    with pytest.raises(targets.FuzzFailure, match="does not name"):
        targets.run_case(_target(read), _case())

    def read_ok(d):
        raise DataError(d / "a.txt", "bad", row=2)

    assert targets.run_case(_target(read_ok), _case()).label == "error_located"


def test_invalid_data_slow_reads_and_large_allocations_fail():
    def check(r, f):
        assert np.isfinite(r).all(), "non-finite"

    with pytest.raises(targets.FuzzFailure, match="non-finite"):
        targets.run_case(_target(lambda d: np.array([np.nan]), check), _case())

    def slow(d):
        t0 = time.process_time()
        while time.process_time() - t0 < 1.2:
            pass

    with pytest.raises(targets.FuzzFailure, match="CPU"):
        targets.run_case(_target(slow), _case())
    with pytest.raises(targets.FuzzFailure, match="peak traced memory"):
        targets.run_case(_target(lambda d: np.ones(30_000_000).sum()), _case())


def test_mutations_change_the_bytes_they_claim_to():
    src = mutators.RandomSource(0)
    data = b"frame,x\n1,2\n3,4\n"
    assert mutators.empty(data, "text", src) == b""
    assert mutators.encoding(data, "text", mutators.RandomSource(1)) != data
    cut = mutators.truncate_boundary(data, "text", src)
    assert data.startswith(cut) and len(cut) <= len(data)
    depth = targets.encode_biwi_depth(np.array([[0, 5, 5, 0], [0, 0, 7, 0]], np.int16))
    assert targets.biwi_run_boundaries(depth)[:3] == [0, 4, 8]
    assert np.frombuffer(depth, "<i4", 4).tolist() == [4, 2, 1, 2]
    bomb = mutators.zip_bomb(targets.TARGETS["utmultiview"].seed_files[0][targets.UT_ZIP], "zip", src)
    assert len(bomb) < 1_000_000  # 20 MB of zeros, deflated
