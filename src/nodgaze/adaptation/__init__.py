"""Few-shot person-specific gaze adaptation (thesis §6.5-6.6): LinAdap, SVRAdap, FTAdap, DiffNet and
RedFTAdap behind one interface (``fit(references)``, ``predict(samples)``), and the protocol runner.
See docs/adaptation.md."""

from nodgaze.adaptation.methods import (Adapter, CrossSubject, DiffNet, DiffNetAdap, FTAdap, LinAdap, RedFTAdap,
                                        SVRAdap)
from nodgaze.adaptation.protocol import ProtocolResult, run_protocol

__all__ = ["Adapter", "CrossSubject", "DiffNet", "DiffNetAdap", "FTAdap", "LinAdap", "ProtocolResult", "RedFTAdap",
           "SVRAdap", "run_protocol"]
