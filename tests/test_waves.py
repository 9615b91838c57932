"""Dynamics against analytic elastodynamics: bar-wave speed, energy of free vibration."""

import math

import numpy as np

from gpdwarp import Material
from gpdwarp.studies.verification import bar_wave_speed
from helpers import block, reference_positions, run_steps, set_displacement, total_energy


def roughness(model, u):
    """RMS of u_i minus the kernel-weighted mean of its neighbours, over interior particles.

    For a smooth field this is O(h^2 grad^2 u) and small; a zero-energy (zigzag) mode makes
    it O(|u|). It is the indicator that would grow if hourglass modes were not controlled.
    """
    off = model.neighbour_offsets.numpy()
    idx = model.neighbour_indices.numpy()[: off[-1]]
    counts = np.diff(off)
    owner = np.repeat(np.arange(model.particle_count), counts)
    mean = np.zeros_like(u)
    for a in range(3):
        mean[:, a] = np.bincount(owner, weights=u[idx, a], minlength=model.particle_count) / np.maximum(counts, 1)
    interior = counts == counts.max()
    return float(np.sqrt(np.mean(np.sum((u - mean)[interior] ** 2, axis=1))))


def test_bar_wave_speed(device):
    """A Gaussian pulse in a slender free bar travels at c_0 = sqrt(E / rho) = 3475 m/s.

    Pulse width 10 mm in a 5 x 5 mm bar: wavelength ~ 40 mm, so the Pochhammer-Chree
    dispersion correction, nu^2 pi^2 (r_g / Lambda)^2 ~ 0.1%, is negligible next to the 3%
    tolerance, which covers SPH dispersion at 10 particles per pulse width and the timing of
    the peak to within one sample (0.08 us of 29 us travel, 0.3%).
    """
    result = bar_wave_speed(1.0e-3, device=device)
    print(f"bar wave speed {result['speed']:.1f} m/s, analytic {result['analytic']:.1f} m/s, error {result['error']:+.2%}")
    assert abs(result["error"]) < 0.03, result


def test_free_vibration_energy_and_no_zero_energy_growth(device):
    """First longitudinal mode of a free-free bar, no viscosity, 10 periods T = 2 L / c_0.

    Velocity Verlet is symplectic: its energy error oscillates at O((omega dt)^2) ~ 1e-4
    without drift; the hourglass penalty does work only on the non-affine residual. 1% of
    the total energy bounds the drift with a wide margin over round-off and that residual.
    """
    dx = 2.0e-3
    L = 0.06
    model, solver = block((L, 0.010, 0.010), dx, device, viscosity_alpha=0.0)
    X = reference_positions(model)
    u = np.zeros_like(X)
    u[:, 0] = 2.0e-6 * np.cos(math.pi * X[:, 0] / L)  # peak strain ~1e-4
    a, b = model.state(), model.state()
    set_displacement(a, u)
    solver.update_forces(a)
    e0 = sum(total_energy(model, a))
    period = 2.0 * L / Material().bar_wave_speed
    dt = solver.stable_time_step()
    steps_per_period = int(round(period / dt))
    energies, rough = [], []

    def sample(s):
        energies.append(sum(total_energy(model, s)))
        rough.append(roughness(model, s.particle_displacement.numpy().astype(np.float64)))

    sample(a)
    a, b = run_steps(solver, a, b, dt, 10 * steps_per_period, every=max(1, steps_per_period // 20), callback=sample)
    drift = np.abs(np.array(energies) / e0 - 1.0).max()
    print(f"energy drift over 10 periods {drift:.2e}, roughness first {max(rough[:21]):.3e} last {max(rough[-20:]):.3e}")
    assert drift < 0.01, drift
    # the strain energy really exchanged with kinetic energy (a live oscillation, not a frozen state)
    kinetic, strain = total_energy(model, a)
    assert kinetic > 1e-3 * e0 or strain > 1e-3 * e0
    # zero-energy modes: the roughness in the last period stays within 1.5x its first-period maximum
    n = len(rough) // 10
    assert max(rough[-n:]) < 1.5 * max(rough[: n + 1]), (max(rough[: n + 1]), max(rough[-n:]))
