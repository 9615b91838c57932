"""How close to failure is the rest of the specimen when the first particle fails? (docs/experiments/README.md)

Runs the ucs scene (omega 20, seed 1, dx 2 mm, 2 m/s, default release) step by step to the
first failure and, at that step, gives every intact breakable particle its load factor: the
factor lambda by which its stress would have to grow, proportionally, to meet the 3D Hoek-Brown
criterion. With compression-positive principal stresses in units of the particle's sigma_c,
the criterion (kernels/material.py) is quadratic in lambda:

    4.5 tau^2 lambda^2 + (3 / (2 sqrt 2) m tau - m sigma_m2) lambda - s = 0

It prints the quantiles of lambda, and the share of particles within 2, 5 and 10% of failure.
It also gives each particle its tension margin: the tension [MPa] that, added to its least
compressive principal stress alone (the other two held), meets the criterion; that is the path
along which a crack or a cavity nearby perturbs it.

    .venv/bin/python docs/experiments/failure_margin.py       # ~1 minute
"""

import numpy as np
import warp as wp

wp.config.quiet = True

from gpdwarp.scenarios.ucs import UCS  # noqa: E402
from gpdwarp.core.solver import GPDSolver  # noqa: E402

scene = UCS({"speed": 2.0, "omega": 20.0, "seed": 1, "damage_law": "particle"})
model, options = scene.build("cpu")
solver = GPDSolver(model, **options)
a, b = model.state(), model.state()
dt = solver.stable_time_step()
solver.update_forces(a)
while not a.particle_damage.numpy().any():
    solver.step(a, b, dt)
    a, b = b, a
m, s = model.material.hb_m, model.material.hb_s
sigma = b.particle_stress.numpy().astype(np.float64)  # the step before the first failure
principal = -np.linalg.eigvalsh(sigma)  # compression positive, s1 >= s2 >= s3 (eigvalsh ascends)
sc = model.sigma_c_host[:, None]
s1, s2, s3 = (principal / sc).T
tau = np.sqrt((s1 - s2) ** 2 + (s2 - s3) ** 2 + (s3 - s1) ** 2) / 3.0
A = 4.5 * tau**2
B = 3.0 / (2.0 * np.sqrt(2.0)) * m * tau - m * 0.5 * (s1 + s3)
lam = (-B + np.sqrt(B**2 + 4.0 * A * s)) / (2.0 * A)
keep = model.particle_breakable_host & (b.particle_damage.numpy() == 0)
lam = lam[keep]
axial = float(np.mean(principal[keep, 0])) / 1e6
print(f"first failure at t = {a.time * 1e6:.1f} us; mean axial stress of the breakable particles {axial:.1f} MPa")
print("load factor quantiles (min, 1%, 10%, 50%, 90%):",
      ", ".join(f"{q:.3f}" for q in np.quantile(lam, [0.0, 0.01, 0.1, 0.5, 0.9])))
for margin in (0.02, 0.05, 0.10):
    print(f"within {margin:.0%} of failure (lambda < {1 + margin:.2f}): {np.mean(lam < 1.0 + margin):.2%} of {lam.size}")


def index(s1, s2, s3):
    """kernels/material.py hoek_brown_3d_index on arrays already in units of sigma_c."""
    t = np.sqrt((s1 - s2) ** 2 + (s2 - s3) ** 2 + (s3 - s1) ** 2) / 3.0
    return 4.5 * t**2 + 3.0 / (2.0 * np.sqrt(2.0)) * m * t - m * 0.5 * (s1 + s3) - s


lo, hi = np.zeros_like(s3), np.ones_like(s3)  # tension added to s3, in units of sigma_c
for _ in range(60):
    mid = 0.5 * (lo + hi)
    fails = index(s1, s2, s3 - mid) >= 0.0
    hi = np.where(fails, mid, hi)
    lo = np.where(fails, lo, mid)
margin = (hi * model.sigma_c_host)[keep] / 1e6
print("tension margin [MPa] quantiles (min, 1%, 10%, 50%, 90%):",
      ", ".join(f"{q:.2f}" for q in np.quantile(margin, [0.0, 0.01, 0.1, 0.5, 0.9])))
