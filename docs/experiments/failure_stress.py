"""Under what stress do the particles of the ucs cascade fail? (docs/experiments/README.md)

Runs the ucs scene (omega 20, seed 1, dx 2 mm; the default law) step by step until 80% of the
particles have failed, keeps every particle's principal stresses in the step it fails (the
stress kernel writes the stress it checked, f = 1 in that step with the default timed release),
and prints, by failure order, the medians of the axial (most compressive) and the least
compressive principal stress at failure, compression positive, and s1 / (sigma_c sqrt(s)),
the fraction of the particle's own uniaxial strength that its axial stress reached:

    .venv/bin/python docs/experiments/failure_stress.py [speed]    # ~1 minute at 2 m/s
"""

import sys

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.scenarios.ucs import UCS  # noqa: E402
from gpdwarp.core.solver import GPDSolver  # noqa: E402

speed = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
scene = UCS({"speed": speed, "omega": 20.0, "seed": 1, "damage_law": "particle"})
model, options = scene.build("cpu")
solver = GPDSolver(model, **options)
a, b = model.state(), model.state()
dt = solver.stable_time_step()
solver.update_forces(a)
n = model.particle_count
fail_time = np.full(n, np.nan)
fail_principal = np.zeros((n, 3))
before = np.zeros(n, bool)
while True:
    solver.step(a, b, dt)
    damaged = b.particle_damage.numpy() != 0
    new = damaged & ~before
    if new.any():
        fail_principal[new] = -np.linalg.eigvalsh(b.particle_stress.numpy()[new].astype(np.float64))
        fail_time[new] = b.time
    before = damaged
    a, b = b, a
    if damaged.mean() > 0.8 or a.time > scene.duration:
        break
failed = np.where(~np.isnan(fail_time))[0]
order = failed[np.argsort(fail_time[failed], kind="stable")]
count = len(order)
print(f"speed {speed:g} m/s: {count} failures by t = {a.time * 1e6:.1f} us")
print("| failure order | particles | axial s1 (MPa) | least compressive s3 (MPa) | s1 / (sigma_c sqrt s) |")
print("|---|---|---|---|---|")
for lo, hi in [(0.0, 0.001), (0.001, 0.01), (0.01, 0.05), (0.05, 0.2), (0.2, 0.5), (0.5, 1.0)]:
    part = order[int(lo * count):max(int(hi * count), int(lo * count) + 1)]
    s1, s3 = fail_principal[part, 0], fail_principal[part, 2]
    ratio = s1 / (model.sigma_c_host[part] * np.sqrt(model.material.hb_s))
    print(f"| {lo:.1%} - {hi:.1%} | {len(part)} | {np.median(s1) / 1e6:.1f} | {np.median(s3) / 1e6:.2f} | {np.median(ratio):.2f} |")
