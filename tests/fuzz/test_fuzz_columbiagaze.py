"""Fuzz properties of the ColumbiaGaze reader: the file-name parser (cheap, many cases) and a few image
mutations through the whole reader (dlib is slow), see targets.py."""

from hypothesis import given, settings
from hypothesis import strategies as st

import targets
from hyp import HypSource, fuzz_test, seed_test


@settings(max_examples=300)
@given(st.data())
def test_fuzz_parse_name_mutated(data):
    targets.parse_name_property(targets.mutate_name(HypSource(data)))


@settings(max_examples=200)
@given(st.text(max_size=60))
def test_fuzz_parse_name_any_text(name):
    targets.parse_name_property(name)


test_fuzz_columbiagaze = fuzz_test("columbiagaze")
test_seeds_of_columbiagaze_are_valid = seed_test("columbiagaze")
