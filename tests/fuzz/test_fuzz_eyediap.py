"""Fuzz properties of the Eyediap readers: calibration, frame tables, a whole session (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_eyediap_calibration = fuzz_test("eyediap_calibration")
test_seeds_of_eyediap_calibration_are_valid = seed_test("eyediap_calibration")
test_fuzz_eyediap_table = fuzz_test("eyediap_table")
test_seeds_of_eyediap_table_are_valid = seed_test("eyediap_table")
test_fuzz_eyediap = fuzz_test("eyediap")
test_seeds_of_eyediap_are_valid = seed_test("eyediap")
