"""Single kernels of the fracture step timed on one and on two threads (docs/benchmarks.md).

The ucs specimen at dx = 1 mm (60k particles) under a uniform strain, with random velocities
(so that the viscosity branch of the force kernel runs, unlike in `gpdwarp bench`) and particle
contact switched on. Prints ms per call and ns per neighbour pair, best of five means, for the
force kernel, the stress kernel and particle contact. Run it at two commits to compare them:

    .venv/bin/python docs/experiments/kernel_timing.py        # ~1 minute
"""

import time

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels import damage as damage_kernels
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.core.solver import GPDSolver  # noqa: E402

model, _ = UCS({"dx": 0.001}).build("cpu")
n, pairs = model.particle_count, model.pair_count
X = model.reference_positions_host.astype(np.float64)


def best(fn, repeat=5, rounds=5):
    t = 1e9
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        t = min(t, (time.perf_counter() - t0) / repeat)
    return t


print(f"{n} particles, {pairs / n:.1f} neighbours each")
for threads in (1, 2):
    solver = GPDSolver(model, damage=True, damage_law="particle", threads=threads)
    a, b = model.state(), model.state()
    a.particle_displacement.assign((X * np.array([2.0e-4, -1.0e-3, 2.0e-4])).astype(np.float32))
    a.particle_velocity.assign(np.random.default_rng(0).normal(size=(n, 3)).astype(np.float32))
    solver.update_forces(a)
    solver.contact_active = True
    for name, fn in (
        ("forces", lambda: force_kernels.launch_forces(model, solver, a, a.particle_force)),
        ("stress", lambda: damage_kernels.launch_stress(model, solver, solver.law, a, b, 0.0, 0.0)),
        ("particle contact", lambda: contact_kernels.launch_particle_contact(model, solver, a)),
    ):
        t = best(fn)
        print(f"{threads} thread(s) {name:>16}: {t * 1e3:7.1f} ms, {t / pairs * 1e9:5.1f} ns per pair")
