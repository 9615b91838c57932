"""The fault law (kernels/fault.py, kernels/crack_stress.py): its crack plane, its stress split against
analytic answers, its friction work and energy, the second crack, the crack band, the releases and
re-forms, and the law in the solver (a flaw in compression, a notched bar in tension).

Tolerances: the split is evaluated in float32; stresses of order 100 MPa carry a round-off of about
1e-7 of the largest term, so tractions that vanish analytically are checked to 1e-5 of the stress
scale (a hundred times the round-off, far below any physical traction: 1 kPa at 100 MPa).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

import fault_evaluators as fe
from gpdwarp.core.laws.fault import coulomb_plane_angle
from gpdwarp.core.material import Material
from gpdwarp.kernels import fault as fk

MAT = Material()
LAM, MU = MAT.lame_lambda, MAT.shear_modulus
RESIDUAL_FRICTION = MAT.residual_friction
EPS = 1.0e-5  # relative: see the module docstring


def split(E, n, s, g, slide=1, friction=RESIDUAL_FRICTION):
    """The kernel's fault_stress over arrays: (S, psi, slip, open)."""
    k = len(E)
    out = [wp.zeros(k, dtype=wp.mat33), wp.zeros(k, dtype=float), wp.zeros(k, dtype=wp.vec3),
           wp.zeros(k, dtype=wp.int32)]
    wp.launch(fe.evaluate_fault_stress, dim=k,
              inputs=[wp.array(np.asarray(E, np.float32), dtype=wp.mat33), wp.array(np.asarray(n, np.float32), dtype=wp.vec3),
                      wp.array(np.asarray(s, np.float32), dtype=wp.vec3), wp.array(np.asarray(g, np.float32), dtype=float),
                      LAM, MU, friction, slide],
              outputs=out)
    return [a.numpy().astype(np.float64) for a in out]


def bulk(E):
    E = np.asarray(E, np.float64)
    return LAM * np.trace(E, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) + 2.0 * MU * E


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sym(a, b):
    return 0.5 * (np.einsum("...i,...j->...ij", a, b) + np.einsum("...i,...j->...ij", b, a))


@pytest.fixture
def states(rng):
    """Random strains of 1e-3 and random crack normals."""
    k = 200
    A = rng.normal(0.0, 1.0e-3, (k, 3, 3))
    return 0.5 * (A + A.transpose(0, 2, 1)), unit(rng.normal(size=(k, 3)))


def test_an_open_crack_carries_no_traction_across_and_keeps_the_stress_along_it(states):
    E, n = states
    Sb = bulk(E)
    opening = np.einsum("ki,kij,kj->k", n, Sb, n) > 0.0
    S, psi, _, is_open = split(E[opening], n[opening], np.zeros((opening.sum(), 3)), np.zeros(opening.sum()))
    n, Sb = n[opening], Sb[opening]
    assert opening.sum() > 50 and np.all(is_open == 1)
    scale = np.abs(Sb).max()
    traction = np.einsum("kij,kj->ki", S, n)
    assert np.abs(traction).max() < EPS * scale
    # along the plane: P S_b P - lambda / (lambda + 2 mu) t_n P (the crack opened and slid freely)
    P = np.eye(3) - np.einsum("ki,kj->kij", n, n)
    tn = np.einsum("ki,kij,kj->k", n, Sb, n)
    expected = P @ Sb @ P - (LAM / (LAM + 2 * MU) * tn)[:, None, None] * P
    np.testing.assert_allclose(S, expected, rtol=0, atol=EPS * scale)


def test_a_closed_crack_under_normal_compression_alone_carries_the_bulk_stress(states, rng):
    """Uniaxial strain across the plane (pure normal compression on it) plus any strain along it that
    puts no shear on it: the cracked particle carries what the intact rock carries, whatever g."""
    _, n = states
    k = len(n)
    m = unit(np.cross(n, rng.normal(size=(k, 3))))
    w = np.cross(n, m)
    E = (-1.0e-3 * np.einsum("ki,kj->kij", n, n) + rng.normal(0, 5e-4, (k, 1, 1)) * np.einsum("ki,kj->kij", m, m)
         + rng.normal(0, 5e-4, (k, 1, 1)) * np.einsum("ki,kj->kij", w, w))
    S, _, s, is_open = split(E, n, np.zeros((k, 3)), rng.uniform(0, 1, k))
    assert np.all(is_open == 0)
    np.testing.assert_allclose(S, bulk(E), rtol=0, atol=EPS * np.abs(bulk(E)).max())
    assert np.abs(s).max() == 0.0  # nothing to slide


def test_a_slipping_crack_carries_mu_r_times_its_normal_compression_exactly(states, rng):
    """Closed and sheared past friction: the shear traction on the plane is mu_r p_N exactly (g = 0), along
    the direction the rock would shear it, and the normal traction the bulk's."""
    _, n = states
    k = len(n)
    m = unit(np.cross(n, rng.normal(size=(k, 3))))
    E = -1.0e-3 * np.einsum("ki,kj->kij", n, n) + 2.0e-3 * sym(n, m)  # shear 2 mu 1e-3 = 26 MPa > 0.6 x 21 MPa
    S, _, s, is_open = split(E, n, np.zeros((k, 3)), np.zeros(k))
    Sb = bulk(E)
    assert np.all(is_open == 0)
    t, tb = np.einsum("kij,kj->ki", S, n), np.einsum("kij,kj->ki", Sb, n)
    tn, tbn = np.einsum("ki,ki->k", t, n), np.einsum("ki,ki->k", tb, n)
    tau = t - tn[:, None] * n
    np.testing.assert_allclose(tn, tbn, rtol=EPS)
    np.testing.assert_allclose(np.linalg.norm(tau, axis=1), RESIDUAL_FRICTION * -tbn, rtol=EPS)
    np.testing.assert_allclose(unit(tau), unit(tb - tbn[:, None] * n), atol=EPS)
    np.testing.assert_allclose(np.einsum("ki,ki->k", s, n), 0.0, atol=1e-9)  # the slip lies in the plane


def test_degradation_ends_at_the_bulk_and_the_crack(states):
    """g = 1 is the intact rock, g = 0 the crack alone, and g mixes them linearly."""
    E, n = states
    k = len(E)
    zero = np.zeros((k, 3))
    S1, psi1, _, _ = split(E, n, zero, np.ones(k), slide=0)
    S0, psi0, _, _ = split(E, n, zero, np.zeros(k), slide=0)
    Sh, psih, _, _ = split(E, n, zero, np.full(k, 0.5), slide=0)
    Sb = bulk(E)
    scale = np.abs(Sb).max()
    np.testing.assert_allclose(S1, Sb, rtol=0, atol=EPS * scale)
    np.testing.assert_allclose(psi1, 0.5 * np.einsum("kij,kij->k", Sb, E), rtol=EPS)
    np.testing.assert_allclose(Sh, 0.5 * (S0 + S1), rtol=0, atol=EPS * scale)
    np.testing.assert_allclose(psih, 0.5 * (psi0 + psi1), rtol=EPS)
    assert np.all(psi0 <= psi1 * (1 + EPS))  # the crack holds no more than the rock


def test_energy_at_fixed_strain_never_rises_as_the_crack_slips_or_its_damage_grows(states):
    """At a fixed strain, from a crack just formed (no slip): the slip's return lowers the energy, and so
    does each rise of d at the returned slip (kernels/fault.py, "Energy"); and the stress is the derivative
    of the energy at fixed slip and d (central differences)."""
    E, n = states
    k = len(E)
    zero = np.zeros((k, 3))
    for g in (1.0, 0.7, 0.3):
        _, held, _, _ = split(E, n, zero, np.full(k, g), slide=0)
        S, slid, s, _ = split(E, n, zero, np.full(k, g), slide=1)
        assert np.all(slid <= held * (1 + EPS) + 1e-12)
        previous = slid
        for g_new in np.linspace(g, 0.0, 4)[1:]:
            _, psi, _, _ = split(E, n, s, np.full(k, g_new), slide=0)
            assert np.all(psi <= previous * (1 + EPS) + 1e-12)
            previous = psi
    # dpsi/dE = S at fixed slip and d: the returned state's slip held, a probe of 1e-6 in each component
    # (the energy is quadratic on each branch, so central differences are exact but for round-off)
    S, _, s, _ = split(E, n, zero, np.full(k, 0.5), slide=1)
    h = 1.0e-6
    for a, b in ((0, 0), (0, 1), (1, 2)):
        dE = np.zeros((3, 3))
        dE[a, b] = dE[b, a] = h if a == b else 0.5 * h  # psi(E + dE) - psi(E) = S_ab h either way
        _, up, _, _ = split(E + dE, n, s, np.full(k, 0.5), slide=0)
        _, down, _, _ = split(E - dE, n, s, np.full(k, 0.5), slide=0)
        numeric = (up - down) / (2 * h)
        # the float32 energy (a sum of terms of ~1e5 J/m^3 that partly cancel) carries ~0.06 J/m^3 of round-off
        # (measured: 3e5 Pa of noise differenced over 2e-7): over 2e-6 that is ~3e4 Pa, 3e-4 of a 100 MPa
        # stress; the stress components checked are those above 20% of the largest
        big = np.abs(S[:, a, b]) > 0.2 * np.abs(S).max()
        np.testing.assert_allclose(numeric[big], S[big, a, b], rtol=2e-3)


def test_the_friction_work_of_a_slip_cycle_is_tau_r_times_the_slip():
    """A crack under a fixed normal compression sheared back and forth past friction, booking as the kernel
    does (the return's energy at fixed strain less the explicit step's half, kernels/fault.py "Energy"):
    the total equals tau_r = mu_r p_N times the accumulated slip |ds|. In steady slip each step books
    tau_r |ds| exactly; a step that turns from stick to slip books the trapezoid of its work, whose error is
    at most mu |ds_step|^2 / 2 with ds_step the slip of that step: 2e-4 relative here (4 turns, 400 steps)."""
    n = np.array([0.0, 1.0, 0.0])
    m = np.array([1.0, 0.0, 0.0])
    en = -1.0e-3
    gamma = np.concatenate([np.linspace(0, 4e-3, 101), np.linspace(4e-3, -4e-3, 201)[1:], np.linspace(-4e-3, 0, 101)[1:]])
    E_path = np.array([en * np.outer(n, n) + g * sym(n, m) for g in gamma])
    s = np.zeros(3)
    E_last = E_path[0]
    work, slip = 0.0, 0.0
    for E in E_path[1:]:
        S1, psi1, _, _ = split([E], [n], [s], [0.0], slide=0)
        S2, psi2, s_new, _ = split([E], [n], [s], [0.0], slide=1)
        work += float(psi1[0] - psi2[0] - 0.5 * np.einsum("ij,ij->", S1[0] - S2[0], E - E_last))
        slip += float(np.linalg.norm(s_new[0] - s))
        s, E_last = s_new[0], E
    p_n = -(LAM + 2 * MU) * en
    assert slip > 5e-3  # it slid: sweeps of 16e-3 of shear strain in all, less the elastic parts
    assert work == pytest.approx(RESIDUAL_FRICTION * p_n * slip, rel=2e-3)


def fault_planes(stresses, tensile_strength, beta=None):
    """(mode, normal) of fault_plane at tension-positive stresses [Pa] with no damaged neighbours, each at its
    uniaxial tensile strength [Pa] (one value or one per state; 0: Griffith's rule alone, mode_rule = griffith)."""
    stresses = np.asarray(stresses, np.float32)
    k = len(stresses)
    beta = coulomb_plane_angle(RESIDUAL_FRICTION) if beta is None else beta
    mode, normal = wp.zeros(k, dtype=wp.int32), wp.zeros(k, dtype=wp.vec3)
    strength = np.broadcast_to(np.asarray(tensile_strength, np.float32), (k,)).copy()
    wp.launch(fe.evaluate_fault_plane, dim=k,
              inputs=[wp.array(stresses, dtype=wp.mat33), beta, wp.array(strength, dtype=float),
                      wp.zeros(k + 1, dtype=wp.int32), wp.zeros(1, dtype=wp.int32), wp.zeros(k, dtype=wp.int32),
                      wp.zeros(k, dtype=wp.vec3)],
              outputs=[mode, normal])
    return mode.numpy(), normal.numpy().astype(np.float64)


def test_the_mode_and_the_plane():
    """Uniaxial compression gives a shear crack whose normal lies at 90 - beta from the load, beta = 45 -
    atan(0.6) / 2 = 29.5 deg; uniaxial tension a tensile crack normal to it. Griffith's regimes decide the
    mode (mode_rule = griffith, the default): 4 MPa of lateral tension under 10 MPa of compression is tensile
    (s1 + 3 s3 < 0), under 100 MPa shear (s1 > 3 |s3|), and 2 MPa under 10 MPa is on the compressive side
    (10 > 6): shear; so is 7 MPa under 100 MPa. Under mode_rule = strength, at a tensile strength of 6 MPa, 7
    MPa under 100 MPa is tensile (the tension beyond the tensile strength), the others as before, and 7 MPa
    under 100 MPa is shear for a rock whose tensile strength is 8 MPa."""
    beta = coulomb_plane_angle(RESIDUAL_FRICTION)
    assert math.degrees(beta) == pytest.approx(29.52, abs=0.01)
    stresses = [np.diag([0.0, -100e6, 0.0]), np.diag([0.0, 5e6, 0.0]), np.diag([4e6, -10e6, 0.0]),
                np.diag([2e6, -10e6, 0.0]), np.diag([4e6, -100e6, 0.0]), np.diag([7e6, -100e6, 0.0]),
                np.diag([7e6, -100e6, 0.0])]
    mode, normal = fault_planes(stresses, 0.0, beta)
    assert mode.tolist() == [2, 1, 1, 2, 2, 2, 2]
    angle_to_load = math.degrees(math.acos(abs(normal[0, 1])))
    assert angle_to_load == pytest.approx(90.0 - math.degrees(beta), abs=1e-3)
    assert abs(normal[1, 1]) == pytest.approx(1.0, abs=1e-6) and abs(normal[2, 0]) == pytest.approx(1.0, abs=1e-6)
    mode, normal = fault_planes(stresses, [6e6] * 6 + [8e6], beta)
    assert mode.tolist() == [2, 1, 1, 2, 2, 1, 2]
    assert abs(normal[5, 0]) == pytest.approx(1.0, abs=1e-6)


def brazilian_centre_planes(ratio: float, strength_ratio: float = 0.0, count: int = 200):
    """(mode, normal, tensile direction) of fault_plane at the stress of a Brazilian disc's centre, sigma_t across
    the loaded diameter and -ratio sigma_t along it (tension positive, plane stress), in `count` random
    orientations of the disc, for a particle whose uniaxial tensile strength is strength_ratio sigma_t (0:
    Griffith's rule alone)."""
    from scipy.spatial.transform import Rotation

    st = MAT.uniaxial_tensile_strength
    R = Rotation.random(count, random_state=20261223).as_matrix()
    stresses = np.array([r @ np.diag([st, -ratio * st, 0.0]) @ r.T for r in R])
    mode, normal = fault_planes(stresses, strength_ratio * st)
    return mode, normal, R[:, :, 0]


def test_the_brazilian_disc_centre_cracks_in_tension_across_the_loaded_diameter():
    """The ISRM splitting test's centre, s1 = 3 sigma_t, s3 = -sigma_t (compression positive), lies on Griffith's
    regime boundary s1 + 3 s3 = 0, where his critical crack lies along sigma_1: a tensile crack along the loaded
    diameter, its normal across it. Asserted in 200 random orientations of the disc: every one tensile, the normal
    along the tensile direction to 1e-5 (float32 eigenvectors; without the kernel's rounding margin on the
    boundary, fk.GRIFFITH_BOUNDARY_ROUNDING, 743 of 2000 orientations cracked in shear), under Griffith's rule
    alone (the default) and under mode_rule = strength for a particle whose tensile strength is above the
    tension (1.1 sigma_t). A state 0.1% inside the compressive regime (s1 = 3.003 sigma_t) is shear then: the
    margin is the rounding's only."""
    for strength_ratio in (0.0, 1.1):
        mode, normal, across = brazilian_centre_planes(3.0, strength_ratio)
        assert np.all(mode == fk.FAULT_TENSILE)
        assert np.abs(np.einsum("ij,ij->i", normal, across)).min() > 1.0 - 1.0e-5
        mode, _, _ = brazilian_centre_planes(3.003, strength_ratio)
        assert np.all(mode == fk.FAULT_SHEAR)


def test_a_flat_contact_s_diameter_cracks_in_tension_beyond_griffith_s_regime():
    """mode_rule = strength: under flat platens the centre and the loaded diameter away from it lie inside
    Griffith's compressive regime (s1 from about 3 to 12 |s3| where the 3D Hoek-Brown criterion is met), yet the
    disc splits in tension: a failure whose tension reaches the particle's uniaxial tensile strength is tensile
    across it (under Griffith's rule alone, shear on Coulomb's plane). Asserted at
    s1 = 3.5, 6 and 12 sigma_t with the tension at the tensile strength (every orientation tensile, the normal
    across the diameter to 1e-3) for a particle whose tensile strength is the tension less 1e-3 of it (float32
    principal values and axes at s1 = 12 sigma_t: the tension's eigenvector, a gap of sigma_t from the zero
    through the thickness at a scale of 12 sigma_t, came out within 1.4e-4; 1e-3 bounds it), and shear for a
    particle 1% stronger in tension at s1 = 6 sigma_t (the rule's edge is the tensile strength, no margin)."""
    for ratio in (3.5, 6.0, 12.0):
        mode, normal, across = brazilian_centre_planes(ratio, strength_ratio=1.0 - 1.0e-3)
        assert np.all(mode == fk.FAULT_TENSILE), ratio
        assert np.abs(np.einsum("ij,ij->i", normal, across)).min() > 1.0 - 1.0e-3
    mode, _, _ = brazilian_centre_planes(6.0, strength_ratio=1.01)
    assert np.all(mode == fk.FAULT_SHEAR)


def fault_host(solver, state) -> dict:
    return {**state.numpy(), **solver.output_arrays()}


def test_a_flaw_in_compression_arrests_under_the_fault_law():
    """The single defect of gpdwarp.studies.verification (the uniform prism, one particle made a flaw by hand,
    here a released crack inclined at 45 degrees, DamageLaw.open_pore) loaded to half the prism's strength,
    92 MPa of 185: the failures it causes stay near it (Sammis and Ashby: short cracks that arrest), where
    the particle law's cavity runs away (more than 500 failed by 41.5 MPa, measured with the retired pair law's test at 7b80063).
    Asserted: fewer than 50 failures, all within 5 dx, at 92 MPa. At dx 3 mm (the pore scales with dx,
    the retired tests/test_pair_law.py DEFECT_DX; measured: the flaw alone at 94.1 MPa, as at 2 mm)."""
    from gpdwarp.studies.verification import single_defect

    r = single_defect("fault", 92.0e6, dx=3.0e-3)
    stress, failed, distance = r["stress"], r["failed"], r["distance"]
    print(f"fault law at {stress / 1e6:.1f} MPa: {failed.sum()} failed, farthest {distance[failed].max():.1f} dx")
    assert stress >= 92.0e6 and failed.sum() < 50 and distance[failed].max() <= 5.0  # measured: the flaw alone


def test_the_ledger_books_the_friction_work_and_closes():
    """A coarse ucs run under the fault law (dx 5 mm, 20 m/s): friction work is a term of its own and the
    balance closes as for the other laws at this size (tests/test_ucs_fracture.py: within 6%)."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    run = Run(UCS({"dx": 5.0e-3, "speed": 20.0, "damage_law": "fault"}), None, quiet=True)
    s = run.execute()
    last = run.history[-1]
    print(f"damage {last['damage_dissipation']:.3f} J, friction {last['friction_dissipation']:.3f} J, "
          f"balance {100 * s['energy_balance_error_min']:+.2f}..{100 * s['energy_balance_error_max']:+.2f}%")
    assert last["friction_dissipation"] > 0.0 and last["damage_dissipation"] > 0.0
    assert abs(s["energy_balance_error_max"]) < 0.06 and abs(s["energy_balance_error_min"]) < 0.06


def test_a_rotated_cracked_particle_keeps_its_frame():
    """Objectivity: a block with cracks on 45 degree planes, strained past friction, then the same strain
    with a rigid rotation of 90 degrees about z on top: the Cauchy stress is the rotated one, R sigma R^T
    (the crack's normal lives in the reference frame and turns with the particle)."""
    from helpers import block, set_displacement

    model, solver = block((0.010, 0.010, 0.010), 2.0e-3, "cpu", damage=True, damage_law="fault")
    X = model.reference_positions_host.astype(np.float64)
    strain = np.array([[-4e-4, 6e-4, 0.0], [6e-4, -8e-4, 0.0], [0.0, 0.0, 1e-4]])
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    c = X.mean(axis=0)
    stresses = []
    for rotation in (np.eye(3), R):
        state = model.state()
        solver.law.set_cracks(state, np.arange(model.particle_count), (1.0, 1.0, 0.0), 1.0)
        solver.reset_caches(state)
        x = c + ((X - c) @ (np.eye(3) + strain).T) @ rotation.T
        set_displacement(state, x - X)
        solver.update_forces(state)
        stresses.append(state.particle_stress.numpy().astype(np.float64))
    expected = np.einsum("ij,pjk,lk->pil", R, stresses[0], R)
    # the floor of a rigid 90 degree rotation in float32, 1e-6 E (tests/test_elastic_kernels.py; measured
    # here 9 kPa on stresses of 32 MPa): a crack frame that did not turn would be off by the stress itself
    np.testing.assert_allclose(stresses[1], expected, rtol=0, atol=1.0e-6 * MAT.youngs_modulus)
    assert np.abs(stresses[1] - stresses[0]).max() > 0.3 * np.abs(stresses[0]).max()  # the rotation shows


# ---------------------------------------------------------------------------------- the second crack


def staged(E, n1, n2, stage=1, g=0.0, s1=None, s1b=None, s2=None, slide=1, friction=RESIDUAL_FRICTION):
    """The kernel's staged_stress past the first crack over arrays: (S, psi, slip1b, slip2, open1, open2)."""
    k = len(E)
    zero = np.zeros((k, 3))
    arr = lambda a, t: wp.array(np.asarray(a, np.float32), dtype=t)  # noqa: E731
    out = [wp.zeros(k, dtype=wp.mat33), wp.zeros(k, dtype=float), wp.zeros(k, dtype=wp.vec3), wp.zeros(k, dtype=wp.vec3),
           wp.zeros(k, dtype=wp.int32), wp.zeros(k, dtype=wp.int32)]
    wp.launch(fe.evaluate_staged_stress, dim=k,
              inputs=[arr(E, wp.mat33), stage, arr(np.broadcast_to(g, (k,)), float), arr(n1, wp.vec3),
                      arr(zero if s1 is None else s1, wp.vec3), arr(n2, wp.vec3), arr(zero if s1b is None else s1b, wp.vec3),
                      arr(zero if s2 is None else s2, wp.vec3), LAM, MU, friction, slide],
              outputs=out)
    return [a.numpy().astype(np.float64) for a in out]


def test_two_open_orthogonal_cracks_carry_only_the_stress_along_both_planes(rng):
    """Cracks across x and y, both opened by a lateral extension: the rock between them is a column along z that
    carries sigma_zz = E_young eps_zz and nothing else, whatever the shears (the jumps on the two planes take up
    every strain component with an x or a y in it). To 1e-4 of the stress scale: the jumps' Gauss-Seidel sweeps
    (TWO_CRACK_SWEEPS) converge geometrically, by a factor of about nu / (1 - nu) = 0.3 a sweep for these planes."""
    k = 50
    E = np.zeros((k, 3, 3))
    E[:, 0, 0] = E[:, 1, 1] = 1.0e-3
    E[:, 2, 2] = rng.uniform(-2.0e-3, 1.0e-3, k)
    shear = rng.normal(0.0, 3.0e-4, (k, 3))
    for (a, b), c in zip(((0, 1), (0, 2), (1, 2)), range(3)):
        E[:, a, b] = E[:, b, a] = shear[:, c]
    x, y = np.tile([1.0, 0.0, 0.0], (k, 1)), np.tile([0.0, 1.0, 0.0], (k, 1))
    S, psi, _, _, o1, o2 = staged(E, x, y)
    expected = np.zeros((k, 3, 3))
    expected[:, 2, 2] = MAT.youngs_modulus * E[:, 2, 2]
    scale = MAT.youngs_modulus * 1.0e-3
    print("worst departure / scale", np.abs(S - expected).max() / scale)
    assert np.all(o1 == 1) and np.all(o2 == 1)
    assert np.abs(S - expected).max() < 1.0e-4 * scale
    assert psi == pytest.approx(0.5 * MAT.youngs_modulus * E[:, 2, 2] ** 2, rel=1e-3, abs=1e-4 * scale * 1e-3)


def test_a_second_crack_in_a_slid_particle_opens_under_lateral_tension():
    """A shear crack at 29.5 deg to the load (y), its normal in the x-y plane, closed and sliding, under axial
    compression with the lateral (Poisson) extension of the rock around it, the same along x and z. Sliding
    takes up the extension along x (the slip has an x component) but not along the crack's strike z: the slid
    particle is in tension along z (measured +7.7 MPa), which a second crack across z takes: it opens, no
    traction crosses it, and the first crack stays closed with its shear at mu_r p_N."""
    beta = coulomb_plane_angle(RESIDUAL_FRICTION)
    n1 = np.array([[math.cos(beta), math.sin(beta), 0.0]])  # its plane at beta from y
    z = np.array([[0.0, 0.0, 1.0]])
    E = np.diag([8.0e-4, -3.0e-3, 8.0e-4])[None]
    tension = staged(E, n1, z, g=1.0)[0][0, 2, 2]  # g = 1: the first crack alone
    S, psi, s1b, s2, o1, o2 = staged(E, n1, z)
    scale = MAT.youngs_modulus * 3.0e-3
    t1 = S[0] @ n1[0]
    tn1 = t1 @ n1[0]
    tau1 = np.linalg.norm(t1 - tn1 * n1[0])
    print(f"sigma_zz of the slid particle {tension / 1e6:.2f} MPa; open2 {o2[0]}, open1 {o1[0]}, traction across z "
          f"{np.abs(S[0] @ z[0]).max() / scale:.1e} of the scale, tau1 {tau1 / 1e6:.2f} MPa, mu_r p_N "
          f"{RESIDUAL_FRICTION * -tn1 / 1e6:.2f} MPa, slip {np.linalg.norm(s1b):.2e}")
    assert tension > 0.0 and np.linalg.norm(s1b) > 1e-3  # it slid, and the strike direction is in tension
    assert o2[0] == 1 and o1[0] == 0 and tn1 < 0.0
    assert np.abs(S[0] @ z[0]).max() < 1.0e-4 * scale
    assert tau1 == pytest.approx(RESIDUAL_FRICTION * -tn1, rel=1e-3)


def test_two_crack_energy_at_fixed_strain_never_rises_as_either_crack_slips_or_releases(rng):
    """At a fixed strain: the slips' return (slide) never raises the energy of a particle past its first crack,
    at stage 1 (the first crack alone -> both) or stage 2 (both -> the granular point); and the release, whose
    energy is linear in g between the state it leaves and the one it goes onto, advances (stage_release) only
    where the latter holds no more energy, so psi falls over g = 1 -> 0 wherever the kernel releases, and the
    kernel holds g elsewhere (the slips of the two configurations, taken at random here, can make crack 1 alone
    hold less). Random strains of 1e-3, random planes and slips; to 1e-6 of the energy scale (float32)."""
    k = 300
    A = rng.normal(0.0, 1.0e-3, (k, 3, 3))
    E = 0.5 * (A + A.transpose(0, 2, 1))
    n1, n2 = unit(rng.normal(size=(k, 3))), unit(rng.normal(size=(k, 3)))
    tangent = lambda n: np.cross(n, rng.normal(0.0, 3.0e-4, (k, 3)))  # noqa: E731
    s1, s1b, s2 = tangent(n1), tangent(n1), tangent(n2)
    tol = 1e-6 * MAT.youngs_modulus * 1.0e-6
    arr = lambda a, t: wp.array(np.asarray(a, np.float32), dtype=t)  # noqa: E731
    for stage in (1, 2):
        for g in (1.0, 0.5):
            held = staged(E, n1, n2, stage, g, s1, s1b, s2, slide=0)[1]
            assert np.all(staged(E, n1, n2, stage, g, s1, s1b, s2, slide=1)[1] <= held + tol), (stage, g)
        path = np.array([staged(E, n1, n2, stage, g, s1, s1b, s2, slide=0)[1] for g in (1.0, 0.75, 0.5, 0.25, 0.0)])
        releases = path[-1] <= path[0]
        assert np.all(np.diff(path[:, releases], axis=0) <= tol)
        out = wp.zeros(k, dtype=float)
        wp.launch(fe.evaluate_stage_release, dim=k,
                  inputs=[arr(E, wp.mat33), stage, arr(np.full(k, 0.8), float), 0.5, arr(n1, wp.vec3), arr(s1, wp.vec3),
                          arr(n2, wp.vec3), arr(s1b, wp.vec3), arr(s2, wp.vec3), LAM, MU, RESIDUAL_FRICTION],
                  outputs=[out])
        g_new = out.numpy()
        print(f"stage {stage}: releases at {releases.mean():.0%} of the states")
        assert np.all(g_new[releases] == pytest.approx(0.5)) and np.all(g_new[~releases] == pytest.approx(0.8))


def test_a_rotated_twice_cracked_block_gives_the_rotated_stress(rng):
    """Strain, both normals and all slips turned by a rotation R: the stress is R S R^T (the law is objective in the
    reference frame), to 1e-5 of the stress scale."""
    from scipy.spatial.transform import Rotation

    k = 100
    A = rng.normal(0.0, 1.0e-3, (k, 3, 3))
    E = 0.5 * (A + A.transpose(0, 2, 1))
    n1, n2 = unit(rng.normal(size=(k, 3))), unit(rng.normal(size=(k, 3)))
    s1b, s2 = np.cross(n1, rng.normal(0, 3e-4, (k, 3))), np.cross(n2, rng.normal(0, 3e-4, (k, 3)))
    R = Rotation.random(k, random_state=7).as_matrix()
    S = staged(E, n1, n2, 1, 0.3, s1b, s1b, s2)[0]
    rot = lambda v: np.einsum("kij,kj->ki", R, v)  # noqa: E731
    Er = np.einsum("kij,kjl,kml->kim", R, E, R)
    Sr = staged(Er, rot(n1), rot(n2), 1, 0.3, rot(s1b), rot(s1b), rot(s2))[0]
    scale = MAT.youngs_modulus * 1.0e-3
    assert np.abs(Sr - np.einsum("kij,kjl,kml->kim", R, S, R)).max() < 1.0e-5 * scale


# ------------------------------------------------------------------------------ released cracks


def pulled_apart_layer():
    """A 12 x 6 x 6 mm block at dx 1 mm whose particles at x = 5.5 mm are a complete tensile crack (normal
    x), the halves on either side pulled apart rigidly by 0.3 dx each (the layer with the right half). The
    forces before a step (the layer cracked but still in the sums), then one step, in which the layer's
    crack is open and released, then the forces at the same displacement from the restored caches (the path
    of a restart). Returns the intact particles' largest |stress| after, beside the layer before, and the
    layer's after."""
    from helpers import block, set_displacement

    dx = 1.0e-3
    model, solver = block((0.012, 0.006, 0.006), dx, "cpu", damage=True, damage_law="fault", release="linear")
    X = model.reference_positions_host.astype(np.float64)
    layer = np.flatnonzero(np.abs(X[:, 0] - 0.0055) < 0.25 * dx)
    u = np.zeros_like(X)
    u[:, 0] = np.where(X[:, 0] > 0.0055 - 0.25 * dx, 0.3 * dx, -0.3 * dx)
    states = [model.state(), model.state()]
    solver.law.set_cracks(states[0], layer, (1.0, 0.0, 0.0), 1.0)
    code = states[0].particle_damage.numpy().copy()
    code[layer] = int(fk.FAULT_TENSILE)
    states[0].particle_damage.assign(code)
    solver.reset_caches(states[0])
    set_displacement(states[0], u)
    solver.update_forces(states[0])
    intact = np.ones(model.particle_count, bool)
    intact[layer] = False
    beside = intact & (np.abs(X[:, 0] - 0.0055) < 2.5 * dx)
    sigma_kept = np.abs(states[0].particle_stress.numpy().astype(np.float64)).max(axis=(1, 2))
    solver.step(states[0], states[1], solver.stable_time_step())
    state = states[1]
    set_displacement(state, u)
    solver.reset_caches(state)
    solver.update_forces(state)
    sigma = np.abs(state.particle_stress.numpy().astype(np.float64)).max(axis=(1, 2))
    return sigma[intact].max(), sigma_kept[beside].max(), sigma[layer].max()


def test_a_released_open_crack_is_a_free_surface_its_neighbours_do_not_read():
    """A complete open tensile crack is released as the particle law releases a particle (out of every sum,
    the pairs across it cut, its neighbours' corrections re-formed). Two halves pulled apart rigidly across
    such a layer are then stress free: each half's displacement is linear (a translation), which the
    corrected gradient reproduces exactly (the patch test), so what is left is float32 round-off, bounded
    here by 1e-6 E (the rigid-motion floor of tests/test_elastic_kernels.py). Before its release the
    particles beside the layer read the opening (0.6 dx) through their pairs to it and over it as a strain
    of order 0.6 / 4 (the kernel's reach): far above the tensile strength, which is why an unreleased crack
    band widens (38% of the NSCB disc damaged between bars; docs/history.md)."""
    E = MAT.youngs_modulus
    free, beside_kept, layer_free = pulled_apart_layer()
    print(f"largest |stress| of the intact particles after the release {free / 1e6:.3g} MPa, beside the layer "
          f"before it {beside_kept / 1e6:.3g} MPa; the layer's after {layer_free:.3g} Pa")
    assert free < 1.0e-6 * E and layer_free == 0.0
    assert beside_kept > 10.0 * MAT.uniaxial_tensile_strength


# ---------------------------------------------------------------- the crack band (release = band)

def band_law(peaks, strength, width):
    """(d, t, w) of band cracks whose uncracked rock has read the crack-normal tensions `peaks` [Pa]:
    the damage, the traction t = (1 - d) T across the crack and the opening w = width (T - t) / M."""
    M = LAM + 2.0 * MU
    T = np.asarray(peaks, np.float64)
    d = wp.zeros(len(T), dtype=float, device="cpu")
    wp.launch(fe.evaluate_band_damage, dim=len(T),
              inputs=[wp.array(T.astype(np.float32), dtype=float, device="cpu"), strength, MAT.fracture_energy, M, width],
              outputs=[d], device="cpu")
    d = d.numpy().astype(np.float64)
    t = (1.0 - d) * T
    return d, t, width * (T - t) / M


def test_the_crack_band_softens_linearly_with_its_opening_and_dissipates_g_i_per_crack_area():
    """release = band: a tensile crack's traction falls linearly with its opening, t = f (1 - w / w_c),
    from its strength f at w = 0 to nothing at w_c = 2 G_I / f, the opening smeared over the band's width
    h (Bazant and Oh 1983). So the work of separation, the area under t(w), is G_I per crack area, and a
    particle of the band dissipates G_I dx^2 whatever dx is. Asserted for h = 1 and 2.5 mm and f = the
    uniaxial tensile strength: t(w) on the line to 1e-5 of f (float32 d at T up to 1000 f), the area under it
    (trapezoids, exact on a line) G_I to 1e-4, d never falling as T rises, d = 1 from T_c on."""
    f = MAT.uniaxial_tensile_strength
    w_c = 2.0 * MAT.fracture_energy / f
    for h in (1.0e-3, 2.5e-3):
        T_c = (LAM + 2.0 * MU) * w_c / h
        peaks = np.concatenate([np.linspace(0.5 * f, f, 50), np.linspace(f, T_c, 2001), [1.5 * T_c]])
        d, t, w = band_law(peaks, f, h)
        line = peaks >= f
        print(f"h {h * 1e3:.1f} mm: w_c {w_c * 1e6:.1f} um, T_c / f {T_c / f:.0f}, "
              f"largest |t - f (1 - w / w_c)| / f {np.abs(t - f * (1.0 - w / w_c))[line].max() / f:.1e}")
        assert np.all(d[peaks <= f] == 0.0) and d[-2] == 1.0 and d[-1] == 1.0
        assert np.all(np.diff(d) >= 0.0)
        assert np.abs(t - f * np.clip(1.0 - w / w_c, 0.0, 1.0))[line].max() < EPS * f
        k = (peaks >= f) & (peaks <= T_c)
        work = np.sum(0.5 * (t[k][1:] + t[k][:-1]) * np.diff(w[k]))
        assert abs(work / MAT.fracture_energy - 1.0) < 1.0e-4


def test_a_notched_bar_breaks_along_its_notch_under_the_crack_band_and_spends_g_i_per_cracked_particle():
    """The notched bar of gpdwarp.studies.verification pulled apart (500 us) under release = band:
    measured 72 particles fully cracked (d >= 0.95), all tensile and within 1.5 dx of the notch plane
    (1.9 layers of the 37.5-particle ligament: the two columns either side of the plane, each reading the
    other's displacement across the crack, so the band is two particles wide), pieces of 44.2% and 41.2%,
    and a damage dissipation of 2.49e-2 J: 1.23 G_I per cracked particle's dx^2, 2.36 G_I per ligament area
    (before band cracks could be overtaken 75, 2.48; 2.49 at dx 1 mm: docs/fracture.md, "What a crack
    dissipates"; route (a), the linear release, spends 0.06 G_I per ligament area here: no fracture energy;
    `band_width = 2` 1.06, the next test). Asserted: the cracked particles tensile within 2 dx
    of the plane, 2 pieces of 35-50%, and the dissipation per cracked particle's dx^2 between G_I (each
    complete band crack has spent its G_I dx^2, test above) and 1.3 G_I (the partly softened particles
    beside them add the rest: 23% measured)."""
    from gpdwarp.parts.fragments import SeparatedPieceCounter
    from gpdwarp.studies.verification import notched_bar

    r = notched_bar(damage_law="fault", law_options={"release": "band"})
    model, solver, state, X = r["model"], r["solver"], r["state"], r["reference_positions"]
    host = fault_host(solver, state)
    crack = host["fault_damage"] >= 0.95
    pieces = SeparatedPieceCounter(model)(solver.law.pair_state(model, host)[0])
    spent = r["dissipated"] / (crack.sum() * model.dx**2 * MAT.fracture_energy)
    print(f"cracked {crack.sum()}, within 1.5 dx {np.count_nonzero(np.abs(X[crack, 0] - 0.030) <= 1.5 * model.dx)}, "
          f"pieces {np.round(pieces['shares'], 3).tolist()}, dissipated {r['dissipated']:.3e} J = {spent:.2f} G_I "
          f"per cracked particle's dx^2")
    assert crack.any() and np.abs(X[crack, 0] - 0.030).max() <= 2.0 * model.dx
    assert np.all(host["particle_damage"][crack] == 1)
    assert pieces["5pct"] == 2 and all(0.35 < x < 0.5 for x in pieces["shares"][:2])
    assert 1.0 <= spent <= 1.3


@pytest.mark.parametrize("dx", [2.0e-3])
def test_a_band_two_particles_wide_spends_g_i_per_crack_area_on_the_notched_bar(dx):
    """The notched bar of the test above under `band_width = 2` (h = 2 dx): the crack between two particle
    columns is read as strain by both, so the band the lattice localises in is two particles wide, and at h =
    2 dx each complete band particle spends G_I dx^2 / 2, the two columns G_I per crack area. Measured: 70
    particles complete (of the ligament's 2 x 37.5 band particles), pieces of 44 and 41%, 1.06 G_I per
    ligament area (15 x 10 mm); 1.15 at dx 1 mm (docs/fracture.md, "What a crack dissipates"); at h = dx
    2.36. Asserted: two pieces, and the dissipation per ligament area between 0.9 G_I (the complete band
    alone, 70 of 75 particles: 0.93) and 1.5 G_I (the issue's bound on a split's damage energy: what the
    particles beside the band that began to soften spend, 13% here, and a rougher crack's extra area)."""
    from gpdwarp.parts.fragments import SeparatedPieceCounter
    from gpdwarp.studies.verification import notched_bar

    r = notched_bar(dx=dx, damage_law="fault", law_options={"release": "band", "band_width": 2.0})
    model, solver, state = r["model"], r["solver"], r["state"]
    host = fault_host(solver, state)
    pieces = SeparatedPieceCounter(model)(solver.law.pair_state(model, host)[0])
    per_area = r["dissipated"] / (MAT.fracture_energy * 0.015 * 0.010)
    print(f"complete {(host['fault_damage'] >= 0.95).sum()}, pieces {np.round(pieces['shares'], 3).tolist()}, "
          f"{per_area:.2f} G_I per ligament area")
    assert pieces["5pct"] == 2
    assert 0.9 <= per_area <= 1.5


def flying_halves(steps=40, speed=1.0):
    """A 12 x 6 x 6 mm block at dx 1 mm, a layer at x = 5.5 mm just cracked in tension (normal x, d = 0,
    the linear release over one crossing), the halves flying apart at `speed` [m/s] (v_x = speed tanh((x -
    6 mm) / 2 mm)): the layer releases after about 12 steps and leaves the sums. Returns the
    largest |K + U + D - R - E0| / E0 over the steps (K kinetic, U strain, D damage, viscous and hourglass
    dissipation, R re-forming energy, E0 the initial kinetic energy) and the releases."""
    from helpers import block

    dx = 1.0e-3
    model, solver = block((0.012, 0.006, 0.006), dx, "cpu", damage=True, damage_law="fault", release="linear")
    X = model.reference_positions_host.astype(np.float64)
    a, b = model.state(), model.state()
    layer = np.flatnonzero(np.abs(X[:, 0] - 0.0055) < 0.25 * dx)
    solver.law.set_cracks(a, layer, (1.0, 0.0, 0.0), 0.0)
    code = a.particle_damage.numpy().copy()
    code[layer] = int(fk.FAULT_TENSILE)
    a.particle_damage.assign(code)
    solver.reset_caches(a)
    v = np.zeros_like(X)
    v[:, 0] = speed * np.tanh((X[:, 0] - 0.006) / 0.002)
    a.particle_velocity.assign(v.astype(np.float32))
    dt = 0.5 * solver.stable_time_step()
    solver.update_forces(a)
    m = model.particle_mass.numpy().astype(np.float64)
    E0 = 0.5 * np.sum(m * (v * v).sum(1))
    worst, dissipated = 0.0, 0.0
    for _ in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
        vv = a.particle_velocity.numpy().astype(np.float64)
        dissipated -= dt * float(np.sum(solver.particle_hourglass_power.numpy() + solver.particle_viscous_power.numpy(),
                                        dtype=np.float64))
        total = (0.5 * np.sum(m * (vv * vv).sum(1)) + np.sum(a.particle_strain_energy.numpy(), dtype=np.float64)
                 + np.sum(a.particle_damage_dissipation.numpy(), dtype=np.float64) + dissipated
                 - np.sum(a.particle_reform_energy.numpy(), dtype=np.float64))
        worst = max(worst, abs(total - E0) / E0)
    return worst, int(solver.law.fault_released.numpy().sum())


def test_a_released_crack_leaves_the_sums_between_steps_and_the_ledger_stays_closed():
    """FaultLaw.end_step: the cracks released in a step leave the sums at its end, at fixed displacement
    and velocity, and the next kick reads the re-formed forces. Two halves flying apart across a layer
    that releases: the energy stays within 0.1% of the initial kinetic energy (the
    explicit scheme's own error over 40 steps, 0.07% measured; re-formed between the drift and the second
    kick, as before, the kicks around the re-form read the old and the new forces: 0.75% measured)."""
    worst, released = flying_halves()
    print(f"released {released}, largest ledger error {worst:.3%} of the initial kinetic energy")
    assert released >= 36 and worst < 1.0e-3


def release_by_hand(law, state, particles):
    """The `particles` given complete tensile cracks across x and marked released, as FaultLaw.end_step leaves a
    released crack (the re-form, or solver.reset_caches, still to come). Returns the released flags."""
    law.set_cracks(state, particles, (1.0, 0.0, 0.0), 1.0)
    code = state.particle_damage.numpy().copy()
    code[particles] = int(fk.FAULT_TENSILE)
    state.particle_damage.assign(code)
    released = np.zeros(len(code), np.int32)
    released[particles] = 1
    law.fault_released.assign(released)
    return released


def test_a_released_particle_meets_its_old_neighbours_through_contact():
    """A released particle leaves every sum, so its old neighbours' pairs no longer hold it; what stops it
    passing through them is particle contact (kernels/contact.py), which must not skip a reference pair
    with a released end (it skips reference pairs because the continuum carries them: not this one). An
    interior particle of a 7 mm cube at dx 1 mm, released, moved 0.5 dx towards its +x neighbour: that pair
    is 0.5 dx apart, inside the contact distance d_c = 0.8 dx, and every other pair of it at least 1.1 dx.
    Each then feels the penalty k (d_c - r) along the pair, k = E dx: exact up to float32 (1e-5 relative;
    nothing else acts, the cube unstrained and the released particle out of every sum), and the ledger's
    particle-contact energy is k (d_c - r)^2 / 2 to the same. Without the rule the force was 0 and a
    crushed contact's released particles went through the rock (docs/brazilian.md, the jaws)."""
    from helpers import block

    from gpdwarp.core.energy import particle_contact_energy

    dx = 1.0e-3
    model, solver = block((0.007, 0.007, 0.007), dx, "cpu", damage=True, damage_law="fault")
    law = solver.law
    X = model.reference_positions_host.astype(np.float64)
    centre = X.mean(axis=0)
    i = int(np.argmin(np.linalg.norm(X - centre, axis=1)))
    j = int(np.argmin(np.linalg.norm(X - (X[i] + (dx, 0.0, 0.0)), axis=1)))
    a = model.state()
    release_by_hand(law, a, [i])
    solver.reset_caches(a)
    u = np.zeros_like(X)
    u[i, 0] = 0.5 * dx
    a.particle_displacement.assign(u.astype(np.float32))
    a.force_valid = False
    solver.update_forces(a)
    f = a.particle_force.numpy().astype(np.float64)
    r = np.linalg.norm(X[j] - X[i] - u[i])
    expected = model.contact_stiffness * (model.contact_distance - r)
    print(f"pair at {r / dx:.2f} dx: force on the released particle {f[i]} N, on its neighbour {f[j]} N, "
          f"expected {expected:.4g} N")
    assert f[i][0] == pytest.approx(-expected, rel=1.0e-5) and np.abs(f[i][1:]).max() < 1.0e-5 * expected
    assert f[j][0] == pytest.approx(expected, rel=1.0e-5)
    host = {"particle_damage": a.particle_damage.numpy(), "particle_displacement": a.particle_displacement.numpy(),
            **solver.output_arrays()}
    energy = particle_contact_energy(model, host, reference_bonded=law.reference_pairs_bonded)
    assert energy == pytest.approx(0.5 * model.contact_stiffness * (model.contact_distance - r) ** 2, rel=1.0e-5)


def reform_at_fixed_displacement(reform_cap: bool):
    """A 9 mm cube at dx 1 mm (fault law) under a uniaxial strain of 1e-4 with a random
    displacement of 2e-7 m (0.2% of dx; rough enough that a re-formed correction reads a different strain),
    uncracked; then a layer at x = 4 mm and every fifth particle of the rest are released at once, and the
    neighbours' corrections re-formed at that displacement as FaultLaw.end_step does, with the cap (the law's
    re-form) or without it (the releases and the correction alone). Returns the energy V psi
    of each particle before and after, the re-forming energy booked and the stresses before and after [Pa],
    and the strain offsets."""
    from helpers import block

    dx = 1.0e-3
    from gpdwarp.kernels import correction as correction_kernels

    model, solver = block((0.009, 0.009, 0.009), dx, "cpu", damage=True, damage_law="fault")
    law = solver.law
    X = model.reference_positions_host.astype(np.float64)
    rng = np.random.default_rng(7)
    u = np.zeros_like(X)
    u[:, 0] = 1.0e-4 * X[:, 0]
    u += 2.0e-7 * rng.standard_normal(X.shape)
    a = model.state()
    a.particle_displacement.assign(u.astype(np.float32))
    solver.update_forces(a)
    psi0, stress0 = a.particle_strain_energy.numpy().astype(np.float64), a.particle_stress.numpy().astype(np.float64)
    out = np.flatnonzero((np.abs(X[:, 0] - 0.004) < 0.25 * dx) | (np.arange(len(X)) % 5 == 0))
    released = release_by_hand(law, a, out)
    offsets, indices = model.neighbour_offsets.numpy(), model.neighbour_indices.numpy()
    dirty = np.zeros(len(X), np.int32)
    for i in out:
        dirty[i] = 1
        dirty[indices[offsets[i]:offsets[i + 1]]] = 1
    solver.particle_dirty.assign(dirty)
    if reform_cap:
        law._reform(solver, a, a)
    else:
        fk.launch_releases(model, solver, law, a, a)
        correction_kernels.launch_correction(model, solver)
    fk.launch_stress_fault(model, solver, law, solver.stress_pass_inputs(a), a, a.time, stepping=False)
    kept = (released == 0) & (dirty != 0)
    return (psi0[kept], a.particle_strain_energy.numpy().astype(np.float64)[kept],
            a.particle_reform_energy.numpy().astype(np.float64)[kept], stress0[kept],
            a.particle_stress.numpy().astype(np.float64)[kept], law.fault_strain_offset.numpy()[kept] if reform_cap
            else None)


def test_a_capped_reform_never_raises_a_particles_energy_and_keeps_its_stress():
    """Where a re-formed correction would raise a particle's energy at fixed displacement, the
    particle keeps the strain it read before (its offset takes the jump). The cube of
    reform_at_fixed_displacement, its neighbourhoods cut by releases: without the cap part of the re-formed
    particles gain energy (the creation the crack band's re-forms showed); with it none gains more than
    float32's rounding of its energy (1e-5 relative: psi is a quadratic form of strains rounded to ~1e-7),
    those that the cap held keep their stress to 1e-3 of the largest (their second Piola-Kirchhoff stress is
    held; the Cauchy stress F S F^T / J moves with the re-formed F, whose jump is the strain jump, a few 1e-4
    here), the others are the uncapped re-form's to
    the digit (they lose energy: the booked re-forming energy is their loss), and the total booked is the
    uncapped one's losses alone."""
    psi0, psi_free, booked_free, _, stress_free, _ = reform_at_fixed_displacement(False)
    psi0c, psi_cap, booked_cap, stress0, stress_cap, offset = reform_at_fixed_displacement(True)
    scale = np.abs(psi0).max()
    gained = psi_free - psi0 > 1.0e-5 * scale
    capped = np.abs(offset).reshape(len(offset), -1).max(axis=1) > 0.0
    print(f"{len(psi0)} re-formed; uncapped: {gained.sum()} gain {np.sum((psi_free - psi0)[gained]):.3e} J, "
          f"booked {booked_free.sum():+.3e} J; capped: {capped.sum()} held, largest gain "
          f"{np.max(psi_cap - psi0c) / scale:+.2e} of the largest energy, booked {booked_cap.sum():+.3e} J")
    assert np.array_equal(psi0, psi0c)
    assert gained.sum() >= 10  # the uncapped re-form does create energy here
    assert np.all(psi_cap - psi0c <= 1.0e-5 * scale)
    assert np.all(booked_cap <= 1.0e-5 * scale)
    assert np.all(capped[gained])
    smax = np.abs(stress0).max()
    assert np.abs(stress_cap[capped] - stress0[capped]).max() <= 1.0e-3 * smax
    np.testing.assert_allclose(stress_cap[~capped], stress_free[~capped], rtol=0, atol=1.0e-5 * smax)
    np.testing.assert_allclose(booked_cap.sum(), np.sum(np.minimum(psi_free - psi0, 0.0)[~capped]),
                               rtol=1.0e-3)


def test_a_band_crack_cuts_the_pairs_across_it_from_its_onset_and_keeps_its_own():
    """release = band: from its onset a tensile band crack cuts its neighbours' pairs across it (the
    Gabriel test of kernels/correction.py, as a released crack does) while it stays in the sums, so they
    read its displacement and not the opening across it; its own pairs stay. One such crack at the centre
    of a 9 mm cube (dx 1 mm): the pairs cut are exactly those that see it under an obtuse angle (the test
    in numpy, float64, the kernel's 1% margin), none of its own, and the others are kept."""
    from helpers import block
    from gpdwarp.kernels import correction as correction_kernels

    dx = 1.0e-3
    model, solver = block((0.009, 0.009, 0.009), dx, "cpu", damage=True, damage_law="fault", release="band")
    X = model.reference_positions_host.astype(np.float64)
    j = int(np.argmin(np.linalg.norm(X - X.mean(axis=0), axis=1)))
    cuts = np.zeros(model.particle_count, np.int32)
    cuts[j] = 1
    solver.particle_cuts.assign(cuts)
    solver.particle_dirty.fill_(1)
    correction_kernels.launch_correction(model, solver)
    offsets, indices = model.neighbour_offsets.numpy(), model.neighbour_indices.numpy()
    owner = np.repeat(np.arange(model.particle_count), np.diff(offsets))
    broken = solver.pair_broken.numpy()[: len(indices)] != 0
    a, b = X[owner] - X[j], X[indices] - X[j]
    neighbours = set(indices[offsets[j]:offsets[j + 1]].tolist())
    near = np.array([o in neighbours and k in neighbours for o, k in zip(owner, indices)])
    obtuse = near & (np.einsum("pi,pi->p", a, b) < -0.01 * np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    own = (owner == j) | (indices == j)
    print(f"pairs cut {broken.sum()}, seeing the crack under an obtuse angle {obtuse.sum()}, its own cut {broken[own].sum()}")
    assert obtuse.sum() > 0 and np.array_equal(broken, obtuse)
    assert not broken[own].any()


def overtaken_block(axis: int, steps: int = 240, strain: float = 6.0e-4):
    """A 6 mm cube at dx 1 mm, every particle a tensile band crack across y a third softened (d = 0.3, its
    strength the particle's tensile strength, set by hand), stretched homogeneously along `axis` (0: x, 1: y)
    and shortened half as much along the other of x and y (u = e x_axis - e/2 x_other, e rising linearly to
    `strain` over `steps` steps, prescribed, at rest). Returns the law's arrays, the final state's Cauchy
    stress [Pa] and the particles' tensile strengths [Pa]."""
    from helpers import block

    dx = 1.0e-3
    model, solver = block((0.006, 0.006, 0.006), dx, "cpu", damage=True, damage_law="fault")
    law, X = solver.law, model.reference_positions_host.astype(np.float64)
    a, b = model.state(), model.state()
    every = np.arange(model.particle_count)
    law.set_cracks(a, every, (0.0, 1.0, 0.0), 0.3)
    a.particle_damage.assign(np.full(model.particle_count, int(fk.FAULT_TENSILE), np.int32))
    strength = model.particle_sigma_c.numpy().astype(np.float64) * MAT.tensile_strength_ratio
    law.fault_threshold.assign(strength.astype(np.float32))
    law.fault_driving.assign(strength.astype(np.float32))
    solver.reset_caches(a)
    dt = solver.stable_time_step()
    for k in range(steps):
        u = np.zeros_like(X)
        e = strain * (k + 1) / steps
        u[:, axis] = e * (X[:, axis] - X[:, axis].mean())
        u[:, 1 - axis] = -0.5 * e * (X[:, 1 - axis] - X[:, 1 - axis].mean())
        a.particle_displacement.assign(u.astype(np.float32))
        a.particle_velocity.zero_()
        a.force_valid = False
        solver.step(a, b, dt)
        a, b = b, a
    return fault_host(solver, a), a.particle_stress.numpy().astype(np.float64), strength


def test_a_softening_band_crack_overtaken_off_its_plane_completes_and_stops_carrying_that_tension():
    """A band crack across y, a third softened, pulled across x to 6e-4 and pressed across y (overtaken_block;
    E e = 19 MPa, 2.8 times the tensile strength, the crack closed): its particle's stress meets the criterion
    off the crack's plane, so the crack completes over the release time (kernels/fault.py overtake_band) and a
    second crack across x takes the tension. Without the rule the particles carried 18 MPa across x at d 0.3
    (2.5-2.8 times their tensile strength, measured; the NSCB's top row, docs/fracture.md). Asserted: every
    particle overtaken, complete (d = 1) and on its second crack, and the tension across x below the
    particles' tensile strength (measured: none left, the second crack open). Pulled along y instead, across
    the crack's own plane, nothing is overtaken: the band softens it by its opening (median d 0.64)."""
    host, S, strength = overtaken_block(axis=0)
    print(f"across x: overtaken {host['fault_overtaken'].mean():.2f}, complete {(host['fault_damage'] >= 1).mean():.2f}, "
          f"second crack {(host['fault_stage'] >= 1).mean():.2f}, largest sigma_xx / sigma_t {(S[:, 0, 0] / strength).max():.3f}")
    assert np.all(host["fault_overtaken"] == 1) and np.all(host["fault_damage"] >= 1.0)
    assert np.all(host["fault_stage"] >= 1)
    assert np.all(S[:, 0, 0] < strength)
    host, S, strength = overtaken_block(axis=1)
    print(f"across y: overtaken {host['fault_overtaken'].mean():.2f}, median d {np.median(host['fault_damage']):.2f}")
    assert not host["fault_overtaken"].any()
