"""From a recording to a timeline of head pose, nods and shakes, and per-eye gaze (``python analyze.py``;
docs/analysis.md): :mod:`.tasks` (the analysis), :mod:`.inputs` (RGB-D folder, BIWI, video), :mod:`.rgbpose`
(RGB-only head pose), :mod:`.eyemodel` (eyeball placement, normalised eye crops), :mod:`.timeline`
(``timeline.json`` / ``.csv``), :mod:`.render` (annotated MP4, summary PNG); the embedded synthetic RGB-D conversation with
ground truth is a generator, :mod:`nodgaze.synth.rgbd.conversation`."""
