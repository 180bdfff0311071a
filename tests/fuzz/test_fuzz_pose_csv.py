"""Fuzz properties of the pose and gesture CSV readers (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_pose_csv = fuzz_test("pose_csv")
test_seeds_of_pose_csv_are_valid = seed_test("pose_csv")
test_fuzz_gestures_csv = fuzz_test("gestures_csv")
test_seeds_of_gestures_csv_are_valid = seed_test("gestures_csv")
