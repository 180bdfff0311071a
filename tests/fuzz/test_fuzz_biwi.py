"""Fuzz properties of the BIWI readers: depth .bin, .cal, pose .txt, one frame / a sequence (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_biwi_depth = fuzz_test("biwi_depth")
test_seeds_of_biwi_depth_are_valid = seed_test("biwi_depth")
test_fuzz_biwi_cal = fuzz_test("biwi_cal")
test_seeds_of_biwi_cal_are_valid = seed_test("biwi_cal")
test_fuzz_biwi_pose = fuzz_test("biwi_pose")
test_seeds_of_biwi_pose_are_valid = seed_test("biwi_pose")
test_fuzz_biwi_frame = fuzz_test("biwi_frame")
test_seeds_of_biwi_frame_are_valid = seed_test("biwi_frame")
