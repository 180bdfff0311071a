"""Fuzz properties of the image reader shared by the dataset readers (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_image = fuzz_test("image")
test_seeds_of_image_are_valid = seed_test("image")
