"""The residual-strength damage law (kernels/residual.py): the return onto the cohesionless
frictional cone against its analytic answers, and the law in the solver."""

import math

import numpy as np
import warp as wp

from gpdwarp import Material
from gpdwarp.kernels import residual as rk
from gpdwarp.kernels.material import RESIDUAL_FRICTION
from gpdwarp.run.checkpoint import solver_arrays
from helpers import block, reference_positions, set_displacement

MAT = Material()
K, G = MAT.bulk_modulus, MAT.shear_modulus
ALPHA = rk.cone_slope()


def returned(E, Ep=None):
    """(S, E_p, psi_trial, psi_new) of the return for each strain of E [n, 3, 3]."""
    E = np.asarray(E, np.float32)
    Ep = np.zeros_like(E) if Ep is None else np.asarray(Ep, np.float32)
    n = len(E)
    out = [wp.zeros(n, dtype=wp.mat33), wp.zeros(n, dtype=wp.mat33), wp.zeros(n, dtype=float), wp.zeros(n, dtype=float)]
    wp.launch(rk.evaluate_residual_return, dim=n, inputs=[wp.array(E, dtype=wp.mat33), wp.array(Ep, dtype=wp.mat33),
                                                          K, G, ALPHA], outputs=out)
    return [a.numpy().astype(np.float64) for a in out]


def p_and_q(S):
    """Pressure (compression positive) and von Mises stress of stresses S [n, 3, 3]."""
    p = -np.trace(S, axis1=1, axis2=2) / 3.0
    s = S + p[:, None, None] * np.eye(3)
    return p, np.sqrt(1.5 * np.einsum("nij,nij->n", s, s))


def test_cone_slope_is_that_of_byerlee_friction():
    """mu_r = 0.6: phi = atan 0.6 = 30.96 deg, alpha = 6 sin phi / (3 - sin phi) = 1.242 (hand value)."""
    s = math.sin(math.atan(RESIDUAL_FRICTION))
    assert abs(ALPHA - 6.0 * s / (3.0 - s)) < 1e-12 and abs(ALPHA - 1.2420) < 1e-3
    assert ALPHA < 1.5  # below 3/2 the cone admits no tension (kernels/residual.py)


def test_uniaxial_trials_return_to_the_cone_at_their_pressure():
    """Uniaxial strain (E_zz = -e: p = K e, q = 2 G e) and uniaxial stress (S_zz = -sigma: p = sigma / 3,
    q = sigma) trials both lie outside the cone (q / p = 2 G / K = 1.44 and 3, against alpha = 1.24): the
    return keeps p and gives q = alpha p exactly. Tolerance 1e-5 relative: float32 arithmetic on
    strains of 1e-3 (the kernel's round-off is a few 1e-7 of the stress scale). The plastic strain
    is deviatoric (non-dilatant return) and E - E_p = C^-1 S; the energy freed is >= 0 and equals
    the analytic (q_tr^2 - q^2) / (6 G) to 1e-4 (a difference of two float32 energies)."""
    e = 1.0e-3
    sigma = 60.0e6
    nu, Ey = MAT.poisson_ratio, MAT.youngs_modulus
    E_strain = np.diag([0.0, 0.0, -e])
    E_stress = np.diag([nu * sigma / Ey, nu * sigma / Ey, -sigma / Ey])
    S, Ep, psi_trial, psi_new = returned([E_strain, E_stress])
    p, q = p_and_q(S)
    p_tr = np.array([K * e, sigma / 3.0])
    q_tr = np.array([2.0 * G * e, sigma])
    assert np.all(q_tr > ALPHA * p_tr)
    assert np.allclose(p, p_tr, rtol=1e-5) and np.allclose(q, ALPHA * p_tr, rtol=1e-5)
    assert np.abs(np.trace(Ep, axis1=1, axis2=2)).max() < 1e-6 * e
    elastic = np.array([E_strain, E_stress]) - Ep
    tr = np.trace(elastic, axis1=1, axis2=2)
    C_elastic = MAT.lame_lambda * tr[:, None, None] * np.eye(3) + 2.0 * G * elastic
    assert np.abs(C_elastic - S).max() < 1e-5 * sigma
    freed = psi_trial - psi_new
    assert np.all(freed > 0.0)
    assert np.allclose(freed, (q_tr**2 - (ALPHA * p_tr) ** 2) / (6.0 * G), rtol=1e-4)
    # returned again from the new plastic strain at the same strain: nothing changes
    S2, Ep2, psi_trial2, psi_new2 = returned([E_strain, E_stress], Ep)
    assert np.abs(S2 - S).max() < 1e-5 * sigma and np.abs(Ep2 - Ep).max() < 1e-6 * e


def test_tensile_trials_open_to_zero_stress():
    """A trial with p <= 0 (uniaxial or hydrostatic tension, or pure shear at p = 0) returns to the
    apex: S = 0 exactly, E_p = E (the particle keeps no elastic strain), all its energy freed. A
    hydrostatic compression is inside the cone and stays elastic, E_p unchanged."""
    e = 1.0e-4
    E = [np.diag([e, 0.0, 0.0]), np.diag([e, e, e]), np.array([[0.0, e, 0.0], [e, 0.0, 0.0], [0.0, 0.0, 0.0]]),
         np.diag([-e, -e, -e])]
    S, Ep, psi_trial, psi_new = returned(E)
    assert np.all(S[:3] == 0.0) and np.all(psi_new[:3] == 0.0)
    assert np.allclose(Ep[:3], np.array(E[:3]), rtol=0.0, atol=1e-7 * e)
    assert np.allclose(S[3], -3.0 * K * e * np.eye(3), rtol=1e-5) and np.all(Ep[3] == 0.0)
    assert psi_trial[3] == psi_new[3]


def test_returned_states_carry_no_tension(rng):
    """Random strains (compressive and tensile, up to 2e-3, from random plastic strains): every
    returned stress lies on or inside the cone (q <= alpha p to 1e-5 relative) and none has a
    tensile principal stress beyond float32 round-off (1e-6 of the stress scale): on the cone the
    most tensile principal stress is at least p (1 - 2 alpha / 3) = 0.17 p. Freed energy >= 0."""
    n = 2000
    E = rng.normal(0.0, 1.0e-3, (n, 3, 3))
    E = 0.5 * (E + np.transpose(E, (0, 2, 1)))
    Ep = rng.normal(0.0, 3.0e-4, (n, 3, 3))
    Ep = 0.5 * (Ep + np.transpose(Ep, (0, 2, 1)))
    S, _, psi_trial, psi_new = returned(E, Ep)
    p, q = p_and_q(S)
    scale = MAT.youngs_modulus * 1.0e-3
    assert np.all(q <= ALPHA * np.maximum(p, 0.0) * (1.0 + 1e-5) + 1e-6 * scale)
    most_tensile = np.linalg.eigvalsh(S)[:, -1]
    assert most_tensile.max() <= 1e-6 * scale
    on_cone = q > 0.5 * ALPHA * p
    assert np.all(-most_tensile[on_cone] >= (1.0 - 2.0 * ALPHA / 3.0) * p[on_cone] * (1.0 - 1e-3) - 1e-6 * scale)
    assert np.all(psi_trial - psi_new >= -1e-6 * np.abs(psi_trial).max())
    assert 0.2 * n < np.count_nonzero(p <= 0.0) < 0.8 * n  # both branches are exercised


def test_failed_block_in_the_solver_returns_and_books_what_it_frees():
    """A 12 x 12 x 12 mm block, every particle failed by hand (shear), under an affine uniaxial
    strain E_zz = -1e-3 set by hand: in the interior (2 dx from the faces, where the corrected
    gradient is exact for an affine field) the solver's stress is the cone's, p = K e and q = alpha p
    (to 3e-3: the cone holds for the second Piola-Kirchhoff stress, the solver reports the Cauchy
    stress, which differs from it by O(e) = 1e-3; the Green-Lagrange strain differs from -e by
    e^2 / 2); the energy
    booked as damage dissipation is the trial energy less what is left; the plastic strain is the
    analytic one and a solver array, so a checkpoint keeps it (gpdwarp/run/checkpoint.py solver_arrays)."""
    dx, e = 2.0e-3, 1.0e-3
    model, solver = block((0.012, 0.012, 0.012), dx, "cpu", damage=True, damage_law="residual")
    assert solver.damage_law == "residual"
    X = reference_positions(model)
    state = model.state()
    state.particle_damage.fill_(2)
    state.particle_damage_time.fill_(0.0)
    u = np.zeros_like(X)
    u[:, 2] = -e * X[:, 2]
    set_displacement(state, u)
    solver.update_forces(state)
    interior = np.all((X > 2.0 * dx) & (X < 0.012 - 2.0 * dx), axis=1)
    sigma = state.particle_stress.numpy().astype(np.float64)[interior]
    p, q = p_and_q(sigma)
    assert interior.sum() >= 8
    assert np.allclose(p, K * e, rtol=3e-3) and np.allclose(q, ALPHA * p, rtol=3e-3)
    V = model.particle_volume.numpy()[interior].astype(np.float64)
    trial = (0.5 * K * e**2 + G * e**2 * (2.0 / 3.0)) * V
    left = state.particle_strain_energy.numpy()[interior]
    booked = state.particle_damage_dissipation.numpy()[interior]
    assert np.allclose(booked + left, trial, rtol=3e-3) and np.all(booked > 0.0)
    arrays = solver_arrays(solver)
    # the deviator scaled by alpha p / q_tr = alpha K / (2 G): E_p,zz = -(2 e / 3)(1 - alpha K / (2 G)) = -9.1e-5
    plastic_zz = arrays["residual_plastic_strain"][interior][:, 2, 2]
    assert np.allclose(plastic_zz, -(2.0 * e / 3.0) * (1.0 - ALPHA * K / (2.0 * G)), rtol=3e-3)
