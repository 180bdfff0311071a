"""Synthetic eyes, UnityEyes-style, over the real UnityEyes assets (thesis §2.3.4, §5.3, §6.4.1).

Public API
    :func:`make_gaze_set` — the gaze-set contract (``GazeSamples``, 36x60, 16 lid landmarks + iris centre);
    :func:`render_samples` — the same with groups, 55 landmarks, 3D, segmentation (:class:`EyeSampleSet`);
    :class:`EyeRenderer` / :class:`EyeParams` — one render at a time;
    the eye model they share (landmark layout, eyeball, crop, UnityEyes JSON, segmentation) is
    :mod:`nodgaze.eyes`.
Conventions and what the ``real_like`` domain injects: docs/eyes.md.
"""

from nodgaze.synth.eyeimages.dataset import (DOMAINS, EyeSampleSet, Subject, draw_subjects, make_gaze_set,
                                        render_samples)
from nodgaze.synth.eyeimages.render import EyeParams, EyeRender, EyeRenderer

__all__ = ["DOMAINS", "EyeParams", "EyeRender", "EyeRenderer", "EyeSampleSet", "Subject", "draw_subjects",
           "make_gaze_set", "render_samples"]
