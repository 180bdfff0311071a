"""Hypothesis glue: a :class:`mutators.Source` that draws from hypothesis, and the per-target test body."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import targets


class HypSource:
    def __init__(self, data):
        self.data = data

    def int(self, lo: int, hi: int) -> int:
        return self.data.draw(st.integers(lo, hi)) if hi > lo else lo

    def bytes(self, n: int) -> bytes:
        return self.data.draw(st.binary(min_size=n, max_size=n))


def fuzz_test(name: str, examples: int | None = None):
    """A test that runs ``examples`` mutated inputs of target ``name`` through :func:`targets.run_case`."""
    target = targets.TARGETS[name]
    n = examples if examples is not None else target.examples

    @settings(max_examples=n, suppress_health_check=list(HealthCheck), deadline=None)
    @given(st.data())
    def test(data):
        case = targets.make_case(target, HypSource(data))
        targets.run_case(target, case)

    test.__name__ = f"test_fuzz_{name}"
    return test


def seed_test(name: str):
    """The unmutated seeds read as valid data (so the invariants are not vacuous)."""
    target = targets.TARGETS[name]

    def test():
        for i, files in enumerate(target.seed_files):
            out = targets.run_case(target, targets.Case(name, i, dict(files), []))
            assert set(out.label.split("|")) == {"valid"}, (name, i, out)

    test.__name__ = f"test_seeds_of_{name}_are_valid"
    return test
