"""Fuzz properties of the UTMultiview reader: label csv + image zip, skip and raise (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_utmultiview = fuzz_test("utmultiview")
test_seeds_of_utmultiview_are_valid = seed_test("utmultiview")
