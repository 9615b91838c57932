"""Verification problems with known answers, shared by the tests, `gpdwarp study convergence` and
docs/experiments: the bar-wave speed (elastic), a single defect in compression and a notched bar
in tension (fracture)."""

from __future__ import annotations

import numpy as np

from gpdwarp.core.geometry import Slit, cuboid
from gpdwarp.core.material import Material
from gpdwarp.core.model import ModelBuilder
from gpdwarp.core.solver import GPDSolver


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


def single_defect(damage_law: str, stop_stress: float, max_failed: int = 500, dx: float = 2.0e-3,
                  speed: float = 0.4) -> dict:
    """The paper's 60 x 50 x 20 mm prism of uniform strength (omega none), with the particle nearest
    its centre made a cavity by hand before loading (the law's DamageLaw.open_pore), loaded at `speed` [m/s] until the platen stress reaches `stop_stress`
    [Pa] or more than `max_failed` particles have failed. The known answer for a pore in
    compression: short cracks from its poles that arrest (Sammis and Ashby 1986).

    Returns stress [Pa] at the stop, the failed mask, each particle's distance from the pore [dx]
    and the solver."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    run = Run(UCS({"omega": None, "speed": speed, "dx": dx, "damage_law": damage_law}), None, quiet=True)
    model, solver, state = run.model, run.solver, run.state
    X = model.reference_positions_host.astype(np.float64)
    pore = int(np.argmin(np.linalg.norm(X - X.mean(axis=0), axis=1)))
    # the law's own cavity (DamageLaw.open_pore): released, all pairs broken, fully damaged, ...
    solver.law.open_pore(solver, state, pore)
    solver.update_forces(state)
    top = model.plane_index("top")
    stress, failed = 0.0, state.particle_damage.numpy() != 0
    while stress < stop_stress and failed.sum() <= max_failed:
        for _ in range(50):
            solver.step(run.state, run.state_next, run.dt)
            run.state, run.state_next = run.state_next, run.state
        stress = float(run.state.plane_force.numpy()[:, top].sum()) / run.scene.probe.area
        failed = run.state.particle_damage.numpy() != 0
    return {"stress": stress, "failed": failed, "distance": np.linalg.norm(X - X[pore], axis=1) / model.dx,
            "solver": solver}


def notched_bar(dx: float = 2.0e-3, speed: float = 0.2, duration: float = 500.0e-6, damage_law: str = "fault",
                material: Material | None = None, law_options: dict | None = None) -> dict:
    """A 60 x 20 x 10 mm bar of uniform strength with a notch (a slit a quarter of its height deep
    at mid-length, x = 30 mm), its end layers clamped and pulled apart at `speed` [m/s] each after
    a 20 us ramp (prescribed, elastic), run for `duration` [s]. The known answer: one mode I crack
    from the notch tip through the ligament. Returns model, solver, final state, the energy the
    damage dissipated [J] and the reference positions [m]. law_options: the law's own (DamageLaw.options)."""
    mat = material or Material()
    L, W, T = 0.060, 0.020, 0.010
    builder = ModelBuilder(mat, dx)
    builder.add_particles(cuboid((L, W, T), dx))
    builder.add_slit(Slit(point=(L / 2, 0.0, 0.0), normal=(1.0, 0.0, 0.0), lo=(-1, -1, -1), hi=(1, W / 4, 1)))
    X = np.concatenate(builder._positions)
    left, right = X[:, 0] < 1.5 * dx, X[:, 0] > L - 1.5 * dx
    model = builder.finalize("cpu", breakable=~(left | right))
    solver = GPDSolver(model, damage=True, damage_law=damage_law, **(law_options or {}))
    a, b = model.state(), model.state()
    dt = solver.stable_time_step()
    ramp = 20.0e-6
    solver.update_forces(a)
    for _ in range(int(duration / dt)):
        solver.step(a, b, dt)
        a, b = b, a
        t = a.time
        travel = 0.5 * t * t / ramp if t < ramp else t - 0.5 * ramp
        u, v = a.particle_displacement.numpy(), a.particle_velocity.numpy()
        u[left, 0], u[right, 0] = -speed * travel, speed * travel
        v[left, 0], v[right, 0] = -speed * min(t / ramp, 1.0), speed * min(t / ramp, 1.0)
        u[left | right, 1:] = 0.0
        v[left | right, 1:] = 0.0
    return {"model": model, "solver": solver, "state": a, "reference_positions": X,
            "dissipated": float(np.sum(a.particle_damage_dissipation.numpy(), dtype=np.float64))}
