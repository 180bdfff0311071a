"""SIGTERM as an exception, and the check a long loop makes once per iteration.

A small module of its own so that a component with a long loop (the HeadFusion tracker's frame loop) can
honour an interrupt without importing the run machinery (:mod:`nodgaze.core.runner`, which installs the
handler for the length of a run).
"""

from __future__ import annotations

import signal
import threading

__all__ = ["Interrupted", "check_interrupt", "install_sigterm", "restore_sigterm"]


class Interrupted(KeyboardInterrupt):
    """SIGTERM, turned into an exception so that ``finally`` blocks flush what a task has written."""


_PENDING: list[int] = []  # signals received during this run (see check_interrupt)


def _on_sigterm(signum, frame):  # noqa: ARG001 — signal handler signature
    _PENDING.append(signum)
    raise Interrupted(f"signal {signum}")


def check_interrupt() -> None:
    """Raise :class:`Interrupted` if a SIGTERM arrived during this run. The handler raises at once, but
    Python runs it at the next bytecode boundary, which can lie inside C code that clears whatever error
    occurs (an attribute lookup with a fallback in a C extension): the exception is then lost and the run
    would go on. Long loops (the tracker's frame loop) call this once per iteration so that the signal
    always stops the run."""
    if _PENDING:
        raise Interrupted(f"signal {_PENDING[-1]}")


def install_sigterm():
    """Install the handler (main thread only) and forget earlier signals; returns the previous handler."""
    if threading.current_thread() is not threading.main_thread():
        return None
    _PENDING.clear()
    return signal.signal(signal.SIGTERM, _on_sigterm)


def restore_sigterm(previous) -> None:
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)
