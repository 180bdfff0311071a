"""Preloaded by the render pool's forkserver (:mod:`nodgaze.synth.eyes.pool`): importing it imports the
renderer and loads its compiled kernels (:func:`nodgaze.synth.eyes.kernels.warm`), once, in the server
process; the workers forked from it inherit both. Nothing else imports this module."""

from nodgaze.synth.eyes import kernels, pool  # noqa: F401

kernels.warm()
