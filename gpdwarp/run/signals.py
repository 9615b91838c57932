"""Signals that reach a run before it can handle them.

A study's pool process (gpdwarp/studies/pool.py) installs `init_pool_process` as its initializer:
a SIGTERM or SIGINT that arrives while the process starts up and imports is held, and the run
takes it (`take_pending_signal`) when it installs its own handlers (gpdwarp/run/runner.py), so
that it stops at its first step with a checkpoint instead of the process dying without one.
"""

from __future__ import annotations

import signal

# a signal that reached this (pool) process before a run could handle it; see take_pending_signal
_pending_signal: list[int] = []


def _remember_signal(signum, frame) -> None:
    _pending_signal.append(signum)


def init_pool_process() -> None:
    """Pool initializer: hold SIGTERM and SIGINT until a run takes them (gpdwarp/run/runner.py)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _remember_signal)


def take_pending_signal() -> int | None:
    """The first signal this process received under _init_pool_process and nobody took yet."""
    if not _pending_signal:
        return None
    signum = _pending_signal[0]
    _pending_signal.clear()
    return signum
