"""The tensor damage law (kernels/tensor.py): the degraded stress against analytic answers, the
growth along tensile principal strains, and the law in the solver."""

import numpy as np
import warp as wp

from gpdwarp import Material
from gpdwarp.kernels import tensor as tk
from gpdwarp.run.checkpoint import solver_arrays
from helpers import block, reference_positions, set_displacement

MAT = Material()
LAM, G = MAT.lame_lambda, MAT.shear_modulus
CN = LAM + 2.0 * G


def degraded(E, D):
    """(S, psi) of tensor_stress for each strain E [n, 3, 3] and damage D [n, 3, 3]."""
    E = np.asarray(E, np.float32)
    D = np.asarray(D, np.float32)
    n = len(E)
    S, psi = wp.zeros(n, dtype=wp.mat33), wp.zeros(n, dtype=float)
    wp.launch(tk.evaluate_tensor_stress, dim=n, inputs=[wp.array(E, dtype=wp.mat33), wp.array(D, dtype=wp.mat33),
                                                        LAM, G], outputs=[S, psi])
    return S.numpy().astype(np.float64), psi.numpy().astype(np.float64)


def elastic(E):
    E = np.asarray(E, np.float64)
    tr = np.trace(E, axis1=-2, axis2=-1)
    S = LAM * tr[..., None, None] * np.eye(3) + 2.0 * G * E
    return S, 0.5 * np.einsum("...ij,...ij->...", S, E)


def grown(D, E, increment):
    D = np.asarray(D, np.float32)
    n = len(D)
    out = wp.zeros(n, dtype=wp.mat33)
    wp.launch(tk.evaluate_damage_growth, dim=n, inputs=[wp.array(D, dtype=wp.mat33),
                                                        wp.array(np.asarray(E, np.float32), dtype=wp.mat33),
                                                        float(increment)], outputs=[out])
    return out.numpy().astype(np.float64)


def test_undamaged_is_elastic_and_a_damaged_direction_keeps_compression():
    """D = 0: the Saint Venant-Kirchhoff stress and energy. D = e_x e_x (x fully damaged): any strain
    whose normal stress across x is compressive is carried as by the intact rock (the crack stays
    closed). Tolerance 1e-5 of the stress scale: float32 arithmetic."""
    e = 1.0e-3
    E = [np.diag([-e, 0.3 * e, 0.2 * e]), np.diag([-e, -e, -e]), np.diag([-e, 0.5 * e, 0.0])]
    S0, psi0 = elastic(E)
    S, psi = degraded(E, np.zeros((3, 3, 3)))
    scale = CN * e
    assert np.abs(S - S0).max() < 1e-5 * scale and np.allclose(psi, psi0, rtol=1e-5)
    assert np.all(S0[:, 0, 0] < 0.0)
    S, psi = degraded(E, [np.diag([1.0, 0.0, 0.0])] * 3)
    assert np.abs(S - S0).max() < 1e-5 * scale and np.allclose(psi, psi0, rtol=1e-5)


def test_fully_damaged_direction_carries_no_tension():
    """D = e_x e_x and uniaxial strain E = e e_x e_x (tension across the crack): the crack opens by
    w = e, the particle is stress free and stores nothing (to 1e-5 of C_n e: float32). A general
    strain with tension across x: S_xx = 0 exactly (the open crack is traction free in its normal),
    the shear S_xy is kept (mode I only), and the in-plane stress is that of the rock with sigma_xx
    relieved: S_yy = (lambda + 2 mu) e_yy + lambda e_zz - lambda^2 / (lambda + 2 mu) (e_yy + e_zz)
    + ... (the plane-stress-like condensation, hand formula below)."""
    e = 1.0e-3
    E1 = np.diag([e, 0.0, 0.0])
    E2 = np.array([[e, 0.3 * e, 0.0], [0.3 * e, -0.4 * e, 0.0], [0.0, 0.0, 0.2 * e]])
    D = np.diag([1.0, 0.0, 0.0])
    S, psi = degraded([E1, E2], [D, D])
    scale = CN * e
    assert np.abs(S[0]).max() < 1e-5 * scale and abs(psi[0]) < 1e-5 * 0.5 * CN * e * e
    # E2: s_x = CN e_xx + LAM (e_yy + e_zz) > 0 opens the crack by w = s_x / CN
    s_x = CN * E2[0, 0] + LAM * (E2[1, 1] + E2[2, 2])
    assert s_x > 0.0
    Ee = E2 - np.diag([s_x / CN, 0.0, 0.0])
    S_expected, psi_expected = elastic(Ee)
    # E2 has shear across x: the crack frame's strain weight (FRAME_STRAIN_WEIGHT = 1e-4) turns the
    # crack normal off x by about 1e-4 x 0.3, hence 3e-5 of the stress scale here
    assert abs(S[1, 0, 0]) < 3e-5 * scale
    assert np.abs(S[1] - S_expected).max() < 3e-5 * scale
    assert abs(S[1, 0, 1] - 2.0 * G * 0.3 * e) < 3e-5 * scale
    assert np.isclose(psi[1], psi_expected, rtol=1e-4)


def test_partial_damage_degrades_uniaxial_strain_by_one_minus_d_and_undamaged_directions_are_kept():
    """Uniaxial strain across a crack of damage d (springs in series, K = C_n (1 - d) / d): S_xx =
    (1 - d) C_n e exactly. Uniaxial tension along an undamaged direction (D = e_x e_x, strain along y
    in uniaxial stress, S_xx = S_zz = 0 at the intact rock's Poisson contraction): nothing changes,
    the crack across x is closed by the contraction... and stays closed (s_x = 0): the stress is the
    intact one. Tolerance 1e-5 (float32)."""
    e = 1.0e-3
    scale = CN * e
    d = np.array([0.0, 0.25, 0.5, 0.9, 1.0])
    E = [np.diag([e, 0.0, 0.0])] * len(d)
    D = [np.diag([dk, 0.0, 0.0]) for dk in d]
    S, psi = degraded(E, D)
    assert np.allclose(S[:, 0, 0], (1.0 - d) * CN * e, rtol=0.0, atol=1e-5 * scale)
    # psi_0 - s^2 d / (2 C_n): at d = 1 a float32 difference of two equal energies, 1e-7 of psi_0
    assert np.allclose(psi, 0.5 * (1.0 - d) * CN * e * e, rtol=1e-4, atol=1e-6 * 0.5 * CN * e * e)
    nu = MAT.poisson_ratio
    Ey = np.diag([-nu * e, e, -nu * e])
    S0, psi0 = elastic([Ey])
    assert abs(S0[0, 0, 0]) < 1e-6 * scale  # uniaxial stress: no normal stress across x
    S, psi = degraded([Ey], [np.diag([1.0, 0.0, 0.0])])
    assert np.abs(S - S0).max() < 1e-5 * scale and np.isclose(psi[0], psi0[0], rtol=1e-5)


def reference_energy(E, D):
    """psi(E; D) in float64 on the host, from the optimality (KKT) conditions of the crack openings:
    the one set of open cracks whose openings are >= 0 and across whose closed cracks the normal
    stress is compressive (an independent criterion from the kernel's least feasible energy)."""
    d, Q = np.linalg.eigh(D)
    S0, psi0 = elastic(E)
    s = np.array([Q[:, k] @ S0 @ Q[:, k] for k in range(3)])
    M = LAM * np.ones((3, 3)) + 2.0 * G * np.eye(3)
    K = CN * (1.0 - d) / np.maximum(d, 1e-9)  # used only where d > 1e-9
    cracked = [k for k in range(3) if d[k] > 1e-9]  # the random frames leave 1e-17 where d = 0
    for mask in range(1 << len(cracked)):
        A = [k for b, k in enumerate(cracked) if (mask >> b) & 1]
        w = np.zeros(3)
        if A:
            H = M[np.ix_(A, A)] + np.diag(K[A])
            w[A] = np.linalg.solve(H, s[A])
        residual = s - M @ w  # normal stress left across each crack plane
        closed = [k for k in cracked if k not in A]
        if np.all(w[A] >= 0.0) and np.all(residual[closed] <= 1e-9 * abs(s).max() + 1e-12 if closed else True):
            return psi0 - s @ w + 0.5 * w @ M @ w + 0.5 * np.sum(K[A] * w[A] ** 2)
    raise AssertionError("no KKT point")


def test_stress_is_the_derivative_of_the_energy_and_the_energy_the_minimum(rng):
    """Random strains (entries about 5e-4) and random damage tensors (distinct eigenvalues in [0, 1],
    often one of them 0 or 1, random frames). (1) S : dE against the central difference of the kernel's
    energy, |dE| = 2e-5: the float32 energy (round-off about 1e-7 psi) and the kinks where a crack
    opens bound the agreement; measured 5e-4 of the largest S : dE, asserted 2e-3. (2) The energy
    equals the float64 host solution of the openings' optimality conditions (in D's own frame) to 3e-4 of psi_0, and lies in
    [0, psi_0]: damage only removes energy."""
    n = 400
    E = rng.normal(0.0, 5.0e-4, (n, 3, 3))
    E = 0.5 * (E + np.transpose(E, (0, 2, 1)))
    Q = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    # distinct damages (a gap of at least 0.05), one of them often 0 or 1
    d = np.sort(rng.uniform(0.0, 0.9, (n, 3)), axis=1) + np.array([0.0, 0.05, 0.1])
    d[:, 0] = np.where(rng.uniform(size=n) < 0.3, 0.0, d[:, 0])
    d[:, 2] = np.where(rng.uniform(size=n) < 0.3, 1.0, d[:, 2])
    D = np.einsum("nik,nk,njk->nij", Q, d, Q)
    dE = rng.normal(0.0, 1.0, (n, 3, 3))
    dE = 0.5 * (dE + np.transpose(dE, (0, 2, 1)))
    dE *= 2.0e-5 / np.linalg.norm(dE, axis=(1, 2))[:, None, None]
    S, psi = degraded(E, D)
    _, psi_plus = degraded(E + dE, D)
    _, psi_minus = degraded(E - dE, D)
    fd = (psi_plus - psi_minus) / 2.0
    work = np.einsum("nij,nij->n", S, dE)
    assert np.abs(fd - work).max() < 2e-3 * np.abs(work).max()
    _, psi0 = elastic(E)
    assert np.all(psi >= 0.0) and np.all(psi <= psi0 * (1.0 + 1e-5) + 1e-12)
    ref = np.array([reference_energy(E[k], D[k]) for k in range(60)])
    err = np.abs(psi[:60] - ref) / psi0[:60]
    assert np.all(err < 3e-4)  # measured 1e-4: the crack frame's strain weight turns it by 1e-4 / gap
    assert np.count_nonzero(psi[:60] < 0.9 * psi0[:60]) > 10  # cracks do open in the sample


def test_growth_follows_the_tensile_principal_strains():
    """Uniaxial compression along z (lateral Poisson strains positive): from D = 0 one step of
    increment r grows d = r^3 along x and y and nothing along z; a fully tensile strain grows all
    three; d along x reaches 1 after 1 / r steps and stays there; D never loses damage under
    compression. Tolerance 1e-6 (float32)."""
    r = 0.1
    e = 1.0e-3
    Ec = np.diag([0.2 * e, 0.2 * e, -e])
    D = grown([np.zeros((3, 3))], [Ec], r)[0]
    assert np.allclose(np.diag(D), [r**3, r**3, 0.0], atol=1e-6) and abs(D[0, 1]) < 1e-6
    Dt = grown([np.zeros((3, 3))], [np.diag([e, 0.5 * e, 0.1 * e])], r)[0]
    assert np.allclose(np.diag(Dt), [r**3] * 3, atol=1e-6)
    D = np.zeros((3, 3))
    for step in range(12):
        D = grown([D], [Ec], r)[0]
    assert np.allclose(np.diag(D), [1.0, 1.0, 0.0], atol=1e-5)
    D2 = grown([D], [np.diag([-e, -e, -e])], r)[0]
    assert np.allclose(D2, D, atol=1e-6)


def test_damaged_block_in_the_solver_books_what_growth_frees_and_keeps_D():
    """A 12 mm block, every particle failed by hand with D = e_x e_x, under an affine uniaxial
    strain E_xx = e set by hand: in the interior (2 dx from the faces, where the corrected gradient
    is exact for an affine field) the stress is zero (to 3e-3 of C_n e: Cauchy against PK2 and
    Green-Lagrange against small strain differ by O(e) = 1e-3) and the strain energy vanishes. D is
    a solver array, so a checkpoint keeps it."""
    dx, e = 2.0e-3, 1.0e-3
    model, solver = block((0.012, 0.012, 0.012), dx, "cpu", damage=True, damage_law="tensor")
    assert solver.damage_law == "tensor"
    X = reference_positions(model)
    state = model.state()
    state.particle_damage.fill_(1)
    state.particle_damage_time.fill_(0.0)
    D = np.zeros((model.particle_count, 3, 3), np.float32)
    D[:, 0, 0] = 1.0
    solver.law.tensor_damage.assign(D)
    u = np.zeros_like(X)
    u[:, 0] = e * X[:, 0]
    set_displacement(state, u)
    solver.update_forces(state)
    interior = np.all((X > 2.0 * dx) & (X < 0.012 - 2.0 * dx), axis=1)
    assert interior.sum() >= 8
    sigma = state.particle_stress.numpy().astype(np.float64)[interior]
    assert np.abs(sigma).max() < 3e-3 * CN * e
    V = model.particle_volume.numpy()[interior].astype(np.float64)
    assert np.all(state.particle_strain_energy.numpy()[interior] < 3e-3 * 0.5 * CN * e * e * V)
    arrays = solver_arrays(solver)
    assert np.allclose(arrays["tensor_damage"][:, 0, 0], 1.0)


def test_equal_damages_take_the_strain_frame_and_do_not_depend_on_how_D_is_written(rng):
    """D = I (every direction fully damaged): a no-tension material. Its energy is that of the
    openings along the strain's principal directions (the host reference in E's frame, to 1e-4 of
    psi_0) and the same for D written with round-off in any frame; a strain with all principal
    strains compressive keeps the intact energy. D = diag(1, 1, 0) under an in-plane shear strain:
    the in-plane tension is relieved along its own principal direction (the same energy when the
    damage plane's basis is rotated)."""
    n = 50
    E = rng.normal(0.0, 5.0e-4, (n, 3, 3))
    E = 0.5 * (E + np.transpose(E, (0, 2, 1)))
    Q = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    D = np.einsum("nik,njk->nij", Q, Q)  # I up to round-off, in a random frame
    S, psi = degraded(E, D)
    _, psi0 = elastic(E)
    ref = []
    for k in range(n):
        e, P = np.linalg.eigh(E[k])
        ref.append(reference_energy(np.diag(e), np.eye(3)))
    assert np.all(np.abs(psi - np.array(ref)) < 1e-4 * psi0)
    Ec = -np.diag([1.0e-3, 0.5e-3, 0.2e-3])
    assert np.isclose(degraded([Ec], [np.eye(3)])[1][0], elastic(Ec)[1], rtol=1e-5)
    e = 1.0e-3
    shear = np.array([[0.0, e, 0.0], [e, 0.0, 0.0], [0.0, 0.0, 0.0]])
    c, s_ = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    plane = np.diag([1.0, 1.0, 0.0])
    _, psi_plane = degraded([shear, shear], [plane, R @ plane @ R.T])
    e_p, P = np.linalg.eigh(shear)
    expected = reference_energy(np.diag(e_p), P.T @ plane @ P)
    assert np.allclose(psi_plane, expected, rtol=1e-4) and psi_plane[0] < 0.9 * elastic(shear)[1]
