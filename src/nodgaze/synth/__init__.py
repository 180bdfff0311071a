"""Generators of our own over real models (docs/eyes.md): ``eyes`` (UnityEyes-style eye images), ``rgbd``
(RGB-D head sequences), ``motion`` (conversation head motion)."""
