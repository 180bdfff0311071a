"""Generators of our own over real models (SPEC §2): ``eyes`` (UnityEyes-style eye images), ``rgbd``
(RGB-D head sequences), ``motion`` (conversation head motion)."""
