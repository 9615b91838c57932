"""The stress and particle-contact kernels with and without Warp's SLP depth cap, timed in one process (docs/benchmarks.md).

kernels/forces.py compiles without the cap that Warp's default CPU flags put on LLVM's SLP
vectoriser (`-mllvm=-slp-recursion-max-depth=4`); this script checks whether the other two pair
kernels of a step would gain from the same: it loads copies of kernels/stress.py and
kernels/contact.py with the cap lifted and times them in turn against the committed ones (which
keep Warp's defaults) on the bench's 60k specimen under uniform strain, on 1 or 2 threads.

    .venv/bin/python docs/experiments/stress_kernel_flags.py [THREADS]    # ~1 minute
"""

import importlib.util
import sys
import tempfile
from pathlib import Path

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.kernels import contact, stress  # noqa: E402
from gpdwarp.kernels.forces import CPU_COMPILER_FLAGS  # noqa: E402
from gpdwarp.scenarios.ucs import UCS  # noqa: E402
from gpdwarp.solver import GPDSolver  # noqa: E402
from timing import best  # noqa: E402  (docs/experiments/timing.py)

COMMITTED = 'wp.set_module_options({"enable_backward": False})'
tmp = Path(tempfile.mkdtemp())
uncapped = {}
for module in (stress, contact):
    source = Path(module.__file__).read_text()
    assert COMMITTED in source, f"{module.__name__} no longer sets its module options as this script expects"
    name = module.__name__.rsplit(".", 1)[1] + "_uncapped"
    path = tmp / f"{name}.py"
    path.write_text(source.replace(COMMITTED, f"wp.set_module_options({{'enable_backward': False, "
                                              f"'cpu_compiler_flags': {CPU_COMPILER_FLAGS!r}}})"))
    spec = importlib.util.spec_from_file_location(name, path)
    uncapped[module] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(uncapped[module])

threads = int(sys.argv[1]) if len(sys.argv) > 1 else 1
model, _ = UCS({"dx": 0.001}).build("cpu")
fracture = GPDSolver(model, damage=True, threads=threads)
elastic = GPDSolver(model, damage=False, threads=threads)
a, b = model.state(), model.state()
X = model.reference_positions_host.astype(np.float64)
a.particle_displacement.assign((X * np.array([2.0e-4, -1.0e-3, 2.0e-4])).astype(np.float32))
fracture.update_forces(a)
fracture.contact_active = True
dt = fracture.stable_time_step()
t_new = a.time + dt
variants = {"Warp's default flags (committed)": (stress, contact), "without the SLP cap": (uncapped[stress], uncapped[contact])}
times = {}
for _ in range(4):
    for label, (s, c) in variants.items():
        for kernel, fn in (("stress with the damage check", lambda: s.launch_stress(model, fracture, a, b, t_new, dt)),
                           ("stress, elastic", lambda: s.launch_stress(model, elastic, a, b, t_new, dt)),
                           ("particle contact", lambda: c.launch_particle_contact(model, fracture, b))):
            times.setdefault(kernel, {}).setdefault(label, []).append(best(fn))
print(f"| kernel ({threads} thread(s), 60k) | " + " | ".join(f"{v} (ms)" for v in variants) + " | ratio |")
print("|---|---|---|---|")
for kernel, by in times.items():
    committed, lifted = (min(by[v]) for v in variants)
    print(f"| {kernel} | {committed * 1e3:.1f} | {lifted * 1e3:.1f} | {lifted / committed:.3f} |")
