"""3D gaze estimation (thesis chapter 5): the CLGM (:mod:`~nodgaze.gaze.clgm`), its geometric decoder
(:mod:`~nodgaze.gaze.decoder`), the multitask loss (:mod:`~nodgaze.gaze.losses`), the nets
(:mod:`~nodgaze.gaze.nets`), the Lightning system (:mod:`~nodgaze.gaze.module`), synthetic pretraining and
the CLGM correction (:mod:`~nodgaze.gaze.pretrain`), tasks (:mod:`~nodgaze.gaze.tasks`); and
``nodgaze.gaze.load(ckpt).predict(eye_crops, head_pose)`` to use a trained model (docs/gaze.md)."""

from nodgaze.gaze.loading import load as _load


def load(ckpt, **kwargs):
    """:func:`nodgaze.gaze.loading.load` (imported lazily: torch)."""
    return _load(ckpt, **kwargs)


__all__ = ["load"]
