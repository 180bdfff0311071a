"""Generators of our own over real models (docs/eyes.md): ``eyeimages`` (UnityEyes-style eye images), ``rgbd``
(RGB-D head sequences; ``rgbd.conversation``: the embedded conversation with eyes and gaze truth), ``motion``
(conversation head motion), ``session`` (the embedded multi-party session)."""
