"""The stress and particle-contact kernels with other CPU compiler options, timed in one process (docs/benchmarks.md).

kernels/forces.py compiles without the cap that Warp's default CPU flags put on LLVM's SLP
vectoriser (`-mllvm=-slp-recursion-max-depth=4`) and at -O3; this script checks whether the
other two pair kernels of a step would gain from the same: it loads copies of kernels/damage.py
(the default law's stress pass with the damage check; kernels/stress.py until the laws had homes of
their own) and kernels/contact.py with the options changed (and one copy unchanged, a control for code
placement and the hour's noise) and times them in turn against the committed ones (which keep
Warp's defaults) on the bench's 60k specimen under uniform strain, on 1 or 2 threads.

    .venv/bin/python docs/experiments/stress_kernel_flags.py [THREADS]    # ~1.5 minutes
"""

import importlib.util
import sys
import tempfile
from pathlib import Path

import warp as wp

wp.config.quiet = True

from gpdwarp.kernels import contact, damage  # noqa: E402
from gpdwarp.kernels.forces import CPU_COMPILER_FLAGS  # noqa: E402
from gpdwarp.core.solver import GPDSolver  # noqa: E402
from timing import best, strained_specimen  # noqa: E402  (docs/experiments/timing.py)

COMMITTED = 'wp.set_module_options({"enable_backward": False})'
VARIANTS = {
    "a copy of the committed options (control)": {},
    "without the SLP cap": {"cpu_compiler_flags": CPU_COMPILER_FLAGS},
    "-O3": {"optimization_level": 3},
}
tmp = Path(tempfile.mkdtemp())
variants = {"committed (Warp's defaults)": (damage, contact)}
for k, (label, options) in enumerate(VARIANTS.items()):
    loaded = []
    for module in (damage, contact):
        source = Path(module.__file__).read_text()
        assert COMMITTED in source, f"{module.__name__} no longer sets its module options as this script expects"
        name = f"{module.__name__.rsplit('.', 1)[1]}_variant_{k}"
        path = tmp / f"{name}.py"
        path.write_text(source.replace(COMMITTED, f"wp.set_module_options({{'enable_backward': False, **{options!r}}})"))
        spec = importlib.util.spec_from_file_location(name, path)
        loaded.append(importlib.util.module_from_spec(spec))
        spec.loader.exec_module(loaded[-1])
    variants[label] = tuple(loaded)

threads = int(sys.argv[1]) if len(sys.argv) > 1 else 1
model, fracture, a = strained_specimen(threads=threads, random_velocities=False)
b = model.state()
fracture.contact_active = True
dt = fracture.stable_time_step()
t_new = a.time + dt
times = {}
for _ in range(4):
    for label, (s, c) in variants.items():
        for kernel, fn in (("stress with the damage check",
                            lambda: s.launch_stress(model, fracture, fracture.law, a, b, t_new, dt)),
                           ("particle contact", lambda: c.launch_particle_contact(model, fracture, b))):
            times.setdefault(kernel, {}).setdefault(label, []).append(best(fn))
labels = list(variants)
print(f"| kernel ({threads} thread(s), 60k): ms, ratio to committed | " + " | ".join(labels) + " |")
print("|---|" + "---|" * len(labels))
for kernel, by in times.items():
    base = min(by[labels[0]])
    print(f"| {kernel} | " + " | ".join(f"{min(by[v]) * 1e3:.1f}, {min(by[v]) / base:.3f}" for v in labels) + " |")
