"""The local process pool of `gpdwarp study` and `gpdwarp sweep`, stopped cleanly by a signal.

Without this, SIGTERM to the parent kills only the parent: its pool processes keep running
their runs, and start nothing new only because their queue is gone. Here SIGTERM to the
parent is forwarded to every pool process (each run then writes a checkpoint and an
"interrupted" summary.json, as `gpdwarp run` does on SIGTERM), the runs not yet started are
cancelled, the parent waits for its pool to exit and raises PoolInterrupted (exit code
128 + signal number). Rerunning the same command resumes: complete runs are not redone.

A pool process records a SIGTERM or SIGINT that arrives before its run has installed its own
handlers (while it starts up and imports; `_remember_signal`, installed by the pool's
initializer): the run then stops at its first step with a checkpoint instead of the process
dying without one. Only the interpreter's own start-up, before the initializer, is unguarded.

SIGINT is not forwarded: Ctrl-C in a terminal reaches the whole process group already, and
a second SIGINT would make a run stop without its checkpoint (a repeated SIGTERM is ignored) (gpdwarp/run/runner.py). The
parent still cancels the runs not yet started and waits for the running ones to stop.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from multiprocessing import get_context

from gpdwarp.run.signals import init_pool_process

STOP_TIMEOUT = 60.0  # s

class PoolInterrupted(Exception):
    """A signal stopped a study or sweep; exit_code = 128 + signal number."""

    def __init__(self, signum: int):
        self.signum = signum
        self.exit_code = 128 + signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")


def _forward(signum: int) -> None:
    for child in multiprocessing.active_children():
        try:
            os.kill(child.pid, signum)
        except OSError:  # it has exited meanwhile
            pass


@contextmanager
def interruptible_pool(workers: int):
    """A spawn-context ProcessPoolExecutor that SIGTERM and SIGINT stop as described above."""
    pool = ProcessPoolExecutor(max_workers=max(1, workers), mp_context=get_context("spawn"),
                               initializer=init_pool_process)
    previous = {}

    def handler(signum, frame):
        if signum == signal.SIGTERM:
            _forward(signum)
        raise PoolInterrupted(signum)

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, handler)
    try:
        yield pool
    except PoolInterrupted as exc:
        if exc.signum != signal.SIGTERM:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=False, cancel_futures=True)
        # a signalled run writes its checkpoint within seconds; a pool process that is still
        # there after STOP_TIMEOUT is stuck, and is killed rather than left behind
        deadline = time.monotonic() + STOP_TIMEOUT
        for child in multiprocessing.active_children():
            child.join(max(0.0, deadline - time.monotonic()))
            if child.is_alive():
                child.kill()
        raise
    except BaseException:  # an error of the parent: let the running runs finish, start no more
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        for sig, h in previous.items():
            signal.signal(sig, h)
