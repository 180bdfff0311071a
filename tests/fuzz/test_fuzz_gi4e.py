"""Fuzz properties of the GI4E readers: label files, labels + images (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_gi4e_labels = fuzz_test("gi4e_labels")
test_seeds_of_gi4e_labels_are_valid = seed_test("gi4e_labels")
test_fuzz_gi4e = fuzz_test("gi4e")
test_seeds_of_gi4e_are_valid = seed_test("gi4e")
