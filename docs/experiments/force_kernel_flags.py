"""The force kernel compiled with other CPU compiler options, timed in one process (docs/benchmarks.md).

Copies kernels/forces.py with its module options replaced, loads each copy as a separate module
and times them in turn, round after round, against the kernel as committed (kernels/forces.py:
Warp's default CPU flags without their cap on LLVM's SLP vectoriser) on the bench's 60k specimen
(uniform strain, random velocities), on 1 or 2 threads; it prints the largest force difference
of each. The variants: Warp's default flags as they are (the cap included); plain
-march=native (LLVM's own inlining and SLP settings); -O3 instead of Warp's -O2 for the CPU;
clang's -ffast-math, which also fuses multiplies and adds. -ffast-math is measured, not
proposed: it lets the compiler assume that no NaN or infinity occurs, which the solver's guards
rely on seeing.

    .venv/bin/python docs/experiments/force_kernel_flags.py [THREADS]    # ~2 minutes (compiles four modules)
"""

import importlib.util
import sys
import tempfile
from pathlib import Path

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.kernels import forces as current  # noqa: E402
from gpdwarp.scenarios.ucs import UCS  # noqa: E402
from gpdwarp.solver import GPDSolver  # noqa: E402
from timing import best  # noqa: E402  (docs/experiments/timing.py)

CPU_COMPILER_FLAGS = current.CPU_COMPILER_FLAGS

COMMITTED = 'wp.set_module_options({"enable_backward": False, "cpu_compiler_flags": CPU_COMPILER_FLAGS})'
VARIANTS = {
    "Warp's default flags (SLP depth capped at 4; this kernel before 2026-12-15 #5)": {
        "cpu_compiler_flags": wp.config.cpu_compiler_flags},
    "-march=native (LLVM's defaults)": {"cpu_compiler_flags": "-march=native"},
    "-O3": {"optimization_level": 3, "cpu_compiler_flags": CPU_COMPILER_FLAGS},
    "-ffast-math": {"cpu_compiler_flags": CPU_COMPILER_FLAGS + " -ffast-math"},
}

threads = int(sys.argv[1]) if len(sys.argv) > 1 else 1
source = Path(current.__file__).read_text()
assert COMMITTED in source, "kernels/forces.py no longer sets its module options as this script expects"
tmp = Path(tempfile.mkdtemp())
modules = {"as committed": current}
for k, (label, options) in enumerate(VARIANTS.items()):
    path = tmp / f"forces_variant_{k}.py"
    path.write_text(source.replace(COMMITTED, f"wp.set_module_options({{'enable_backward': False, **{options!r}}})"))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    modules[label] = module

model, _ = UCS({"dx": 0.001}).build("cpu")
solver = GPDSolver(model, damage=True, threads=threads)
state = model.state()
X = model.reference_positions_host.astype(np.float64)
state.particle_displacement.assign((X * np.array([2.0e-4, -1.0e-3, 2.0e-4])).astype(np.float32))
state.particle_velocity.assign(np.random.default_rng(0).normal(0.0, 0.1, X.shape).astype(np.float32))
solver.update_forces(state)
out = {name: wp.zeros_like(state.particle_force) for name in modules}
for name, module in modules.items():
    module.launch_forces(model, solver, state, out[name])
reference = out["as committed"].numpy()
times = {name: [] for name in modules}
for _ in range(5):
    for name, module in modules.items():
        times[name].append(best(lambda: module.launch_forces(model, solver, state, out[name])))
base = min(times["as committed"])
print(f"| options ({threads} thread(s), 60k) | best (ms) | / as committed | largest force difference / largest force |")
print("|---|---|---|---|")
for name in modules:
    diff = np.abs(out[name].numpy() - reference).max() / np.abs(reference).max()
    print(f"| {name} | {min(times[name]) * 1e3:.1f} | {min(times[name]) / base:.3f} | {diff:.1e} |")
