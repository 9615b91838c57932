"""The force kernel of this checkout against that of another commit, timed in one process (docs/benchmarks.md).

Timings of separate runs on this machine drift by up to 2x within an hour; two kernels loaded into
one process and timed in turn, round after round, see the same drift. The script takes
kernels/forces.py and kernels/sph.py of REV from git (`git show`), loads them as a second module,
and times both on the ucs specimen at dx = 1 mm (60k particles) under a uniform strain with random
velocities (so that the viscosity branch runs), on 1 or 2 threads; it also prints the largest
difference of their forces.

    .venv/bin/python docs/experiments/force_kernel_ab.py REV [THREADS]    # ~1 minute
"""

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.kernels import forces as current  # noqa: E402
from timing import best, strained_specimen  # noqa: E402  (docs/experiments/timing.py)

rev = sys.argv[1]
threads = int(sys.argv[2]) if len(sys.argv) > 2 else 1
root = Path(__file__).resolve().parents[2]
tmp = Path(tempfile.mkdtemp())
for name in ("forces", "sph"):
    text = subprocess.run(["git", "-C", str(root), "show", f"{rev}:kernels/{name}.py"], check=True,
                          capture_output=True, text=True).stdout
    text = text.replace("from gpdwarp.kernels.sph import", "from old_sph import")
    (tmp / f"old_{name}.py").write_text(text)
sys.path.insert(0, str(tmp))
spec = importlib.util.spec_from_file_location("old_forces", tmp / "old_forces.py")
old = importlib.util.module_from_spec(spec)
spec.loader.exec_module(old)

model, solver, state = strained_specimen(threads=threads)
out = {"this checkout": wp.zeros_like(state.particle_force), rev: wp.zeros_like(state.particle_force)}
kernels = {"this checkout": current, rev: old}
for name, module in kernels.items():
    module.launch_forces(model, solver, state, out[name])
a, b = (v.numpy() for v in out.values())
print(f"largest force difference / largest force: {np.abs(a - b).max() / np.abs(a).max():.2e}")


times = {name: [] for name in kernels}
for _ in range(6):
    for name, module in kernels.items():
        times[name].append(best(lambda: module.launch_forces(model, solver, state, out[name])))
for name in kernels:
    print(f"{name:14s} best {min(times[name]) * 1e3:7.1f} ms  (rounds: {', '.join(f'{t * 1e3:.1f}' for t in times[name])})")
first, second = (min(times[n]) for n in kernels)
print(f"this checkout / {rev}: {first / second:.3f} on {threads} thread(s)")
