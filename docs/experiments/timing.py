"""The timing helper of the kernel experiments in this folder (run as scripts, so they import it by name)."""

import time


def best(fn, repeat=5):
    """Shortest of `repeat` timed calls of fn [s]: the least disturbed one on a shared machine."""
    t = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - t0)
    return t
