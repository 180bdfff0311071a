"""Fuzz properties of the MPIIGaze readers: dayYY.mat, the evaluation lists with the reader (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_mpiigaze_mat = fuzz_test("mpiigaze_mat")
test_seeds_of_mpiigaze_mat_are_valid = seed_test("mpiigaze_mat")
test_fuzz_mpiigaze = fuzz_test("mpiigaze")
test_seeds_of_mpiigaze_are_valid = seed_test("mpiigaze")
