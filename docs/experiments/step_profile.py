"""Where one solver step's time goes, launcher by launcher, for an elastic and a fracture step (docs/benchmarks.md).

Builds the bench's 60k specimen under a uniform strain, wraps every `launch_*` function the
solver calls so that it synchronises and adds its wall time, and runs ten steps of an elastic
solver and of a fracture solver (contact on, as after the first failure), twice each in turn.

    .venv/bin/python docs/experiments/step_profile.py [THREADS]    # ~30 s; THREADS defaults to all cores
"""

import sys
import time

import warp as wp

wp.config.quiet = True

import gpdwarp.core.solver as solver_module  # noqa: E402
from gpdwarp.core.solver import GPDSolver  # noqa: E402
from timing import strained_specimen  # noqa: E402  (docs/experiments/timing.py)

threads = int(sys.argv[1]) if len(sys.argv) > 1 else None
model, fracture, a = strained_specimen(threads=threads, random_velocities=False)
elastic = GPDSolver(model, damage=False, threads=threads)
b = model.state()
fracture.contact_active = True
dt = fracture.stable_time_step()

spent: dict[str, float] = {}


def timed(name, fn):
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        wp.synchronize()
        spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
        return out
    return wrapper


for module in (solver_module.contact_kernels, solver_module.correction_kernels, solver_module.damage_kernels,
               solver_module.force_kernels, solver_module.integrate_kernels, solver_module.stress_kernels):
    for name in dir(module):
        # the launchers each module defines (not launch_split, which they import)
        if name.startswith("launch_") and getattr(module, name).__module__ == module.__name__:
            setattr(module, name, timed(name[len("launch_"):], getattr(module, name)))

steps = 10
print(f"{model.particle_count} particles, {fracture.threads} thread(s); ms per step")
for label, solver in (("elastic", elastic), ("fracture", fracture)) * 2:
    spent.clear()
    t0 = time.perf_counter()
    for _ in range(steps):
        solver.step(a, b, dt)
    wp.synchronize()
    total = (time.perf_counter() - t0) / steps
    parts = ", ".join(f"{k} {v / steps * 1e3:.1f}" for k, v in sorted(spent.items(), key=lambda kv: -kv[1]))
    print(f"{label:8s} step {total * 1e3:6.1f}: {parts}")
