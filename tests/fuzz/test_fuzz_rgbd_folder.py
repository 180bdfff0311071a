"""Fuzz properties of the RGB-D folder reader: intrinsics.yaml, segments.csv, a whole folder (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_rgbd_intrinsics = fuzz_test("rgbd_intrinsics")
test_seeds_of_rgbd_intrinsics_are_valid = seed_test("rgbd_intrinsics")
test_fuzz_rgbd_segments = fuzz_test("rgbd_segments")
test_seeds_of_rgbd_segments_are_valid = seed_test("rgbd_segments")
test_fuzz_rgbd_folder = fuzz_test("rgbd_folder")
test_seeds_of_rgbd_folder_are_valid = seed_test("rgbd_folder")
