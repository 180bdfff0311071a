"""Preloaded by the render pool's forkserver (:mod:`nodgaze.synth.eyeimages.pool`): importing it imports the
renderer and loads its compiled kernels (:func:`nodgaze.synth.eyeimages.kernels.warm`), once, in the server
process; the workers forked from it inherit both. Nothing else imports this module."""

from nodgaze.synth.eyeimages import kernels, pool  # noqa: F401

kernels.warm()
