"""Elastic verification problems with analytic answers, shared by the tests and `gpdwarp study convergence`."""

from __future__ import annotations

import numpy as np

from gpdwarp.geometry import cuboid
from gpdwarp.material import Material
from gpdwarp.model import ModelBuilder
from gpdwarp.solver import GPDSolver


def bar_wave_speed(dx: float, length: float = 0.24, section: float = 0.005, width: float = 0.010,
                   device="cpu", threads: int | None = None) -> dict:
    """Speed [m/s] of a Gaussian pulse (1/e half-width `width`) in a free slender bar, against c_0.

    The pulse starts right-running (v = -c_0 u'); the arrival times of the peak of the
    cross-section mean axial velocity at two stations, 100 mm apart, give the speed.
    """
    mat = Material()
    builder = ModelBuilder(mat, dx)
    builder.add_particles(cuboid((length, section, section), dx))
    model = builder.finalize(device)
    solver = GPDSolver(model, viscosity_alpha=0.0, threads=threads)
    X = model.reference_positions_host.astype(np.float64)
    c0 = mat.bar_wave_speed
    x0, amp = 0.04, 1.0e-6
    g = amp * np.exp(-(((X[:, 0] - x0) / width) ** 2))
    u = np.zeros_like(X)
    u[:, 0] = g
    v = np.zeros_like(X)
    v[:, 0] = -c0 * g * (-2.0 * (X[:, 0] - x0) / width**2)
    a, b = model.state(), model.state()
    a.particle_displacement.assign(u.astype(np.float32))
    a.particle_velocity.assign(v.astype(np.float32))
    stations = [0.07, 0.17]
    masks = [np.abs(X[:, 0] - (np.floor(s / dx) + 0.5) * dx) < 0.25 * dx for s in stations]
    xs = [float(X[m, 0].mean()) for m in masks]
    dt = solver.stable_time_step()
    steps = int(1.15 * (xs[1] - x0) / c0 / dt)
    signal = np.zeros((steps, 2))
    for k in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
        vx = a.particle_velocity.numpy()[:, 0]
        signal[k] = [vx[m].mean() for m in masks]
    arrival = []
    for s in range(2):
        k = int(np.argmax(signal[:, s]))
        y0, y1, y2 = signal[k - 1 : k + 2, s]
        arrival.append((k + 1 + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)) * dt)  # parabolic peak
    speed = (xs[1] - xs[0]) / (arrival[1] - arrival[0])
    return {"speed": speed, "analytic": c0, "error": speed / c0 - 1.0, "particles": model.particle_count, "steps": steps}
