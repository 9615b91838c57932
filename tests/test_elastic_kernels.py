"""Consistency of the corrected-gradient TLSPH operators: patch test, objectivity, momentum."""

import numpy as np
import pytest

from gpdwarp import Material
from helpers import block, reference_positions, run_steps, set_displacement


def test_patch_test_affine_field_exact_everywhere(device):
    """u = A X gives F = I + A at every particle, corners and faces included.

    The corrected gradient is exact for linear fields in exact arithmetic; what is left is
    float32 round-off of F ~ 1 (eps 6e-8) relative to |A| ~ 2e-3, i.e. ~3e-5: 1e-4 bounds it.
    """
    model, solver = block((0.026, 0.026, 0.026), 2.0e-3, device, origin=(-0.02, -0.003, 0.001))
    X = reference_positions(model)
    A = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [0.0, 3e-4, 1.5e-3]])
    state = model.state()
    set_displacement(state, X @ A.T)
    solver.update_forces(state)
    F = state.particle_deformation_gradient.numpy()
    rel = np.abs(F - (np.eye(3) + A)).max(axis=(1, 2)) / np.abs(A).max()
    assert rel.max() < 1e-4
    # a uniform stress is in equilibrium wherever the particle and all its neighbours have
    # full neighbourhoods (more than two support radii, 4.8 dx, from every face): there the
    # force is round-off of sums of ~50 terms of size f_surface / 10, far below 1e-4 f_surface
    f = np.linalg.norm(state.particle_force.numpy(), axis=1)
    lo, hi = X.min(0), X.max(0)
    deep = np.all((X > lo + 4.9 * 2e-3) & (X < hi - 4.9 * 2e-3), axis=1)
    assert deep.any()
    assert f[deep].max() < 1e-4 * f.max()


def test_rigid_rotation_is_stress_free(device):
    """A 90 degree rigid rotation: F = R, E = 0; stress must stay below 1e-6 E (float32 round-off)."""
    model, solver = block((0.012, 0.016, 0.010), 2.0e-3, device)
    X = reference_positions(model)
    c = X.mean(axis=0)
    for R in (
        np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    ):
        state = model.state()
        set_displacement(state, (X - c) @ R.T + c - X)
        solver.update_forces(state)
        sigma = state.particle_stress.numpy()
        assert np.abs(sigma).max() < 1e-6 * Material().youngs_modulus


def test_linear_momentum_conserved_without_external_force(device, rng):
    """Random initial velocities in a free block: total momentum changes only by round-off.

    Pair forces are antisymmetric bit for bit, so the sum over particles is exact up to the
    float32 round-off of summation: relative to sum |m v| that is ~1e-6 over 200 steps.
    """
    model, solver = block((0.016, 0.012, 0.010), 2.0e-3, device)
    a, b = model.state(), model.state()
    v0 = rng.normal(0.0, 1.0, (model.particle_count, 3))
    a.particle_velocity.assign(v0.astype(np.float32))
    m = model.particle_mass_host[:, None]
    p0 = (m * a.particle_velocity.numpy()).sum(axis=0)
    scale = np.sum(m * np.abs(v0))
    dt = solver.stable_time_step()
    a, b = run_steps(solver, a, b, dt, 200)
    p1 = (m * a.particle_velocity.numpy().astype(np.float64)).sum(axis=0)
    assert np.abs(p1 - p0).max() < 1e-5 * scale
    # the random field excited real motion: stresses are far from zero
    assert np.abs(a.particle_stress.numpy()).max() > 1e5


def test_force_kernel_wendland_form_matches_the_kernel_definition():
    """The division-free W and -dW/dr of the force kernel (sph.wendland_c2_value_and_slope, from
    q and 1/h) against the definitions of kernels/sph.py, from r = 0 to past the support 2h.
    Both are float32 evaluations of one polynomial in a different order: 1e-5 of the peak
    value bounds their round-off (float32 eps 6e-8 times a few dozen operations)."""
    import warp as wp

    from gpdwarp.kernels.sph import evaluate_wendland_forms

    h = 2.4e-3
    r = np.linspace(0.0, 2.1 * h, 200).astype(np.float32)
    out = wp.zeros(r.size, dtype=wp.vec4)
    wp.launch(evaluate_wendland_forms, dim=r.size, inputs=[wp.array(r), h], outputs=[out], device="cpu")
    w, slope, w_ref, slope_ref = out.numpy().T
    assert np.abs(w - w_ref).max() <= 1e-5 * w_ref.max()
    assert np.abs(slope - slope_ref).max() <= 1e-5 * slope_ref.max()
    assert w[r >= 2.0 * h].max() == 0.0 and slope[r >= 2.0 * h].max() == 0.0
