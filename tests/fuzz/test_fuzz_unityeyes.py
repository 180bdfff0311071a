"""Fuzz properties of the UnityEyes readers: the JSON parser, JSON + image pairs (targets.py)."""

from hyp import fuzz_test, seed_test

test_fuzz_unityeyes_json = fuzz_test("unityeyes_json")
test_seeds_of_unityeyes_json_are_valid = seed_test("unityeyes_json")
test_fuzz_unityeyes = fuzz_test("unityeyes")
test_seeds_of_unityeyes_are_valid = seed_test("unityeyes")
