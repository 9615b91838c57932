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


def strained_specimen(threads=None, damage=True, random_velocities=True):
    """The bench's 60k specimen (ucs prism at dx = 1 mm) under its uniform strain (gpdwarp.studies.bench),
    with random velocities (normal, 0.1 m/s: about half the pairs approach, so the viscosity
    branch runs) unless told otherwise, and its forces evaluated: (model, solver, state)."""
    import numpy as np

    from gpdwarp.studies.bench import SIZES, apply_bench_strain
    from gpdwarp.scenarios.ucs import UCS
    from gpdwarp.core.solver import GPDSolver

    model, _ = UCS({"dx": SIZES["60k"]}).build("cpu")
    solver = GPDSolver(model, damage=damage, damage_law="particle", threads=threads)
    state = model.state()
    X = apply_bench_strain(model, state)
    if random_velocities:
        state.particle_velocity.assign(np.random.default_rng(0).normal(0.0, 0.1, X.shape).astype(np.float32))
    solver.update_forces(state)
    return model, solver, state
