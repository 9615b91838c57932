"""Heterogeneity and elastic-brittle damage: Weibull statistics, traction-free damaged particles,
patch test around damage, emptied neighbourhoods, and failure along a stress path."""

import math

import numpy as np
import pytest
from scipy import stats

from gpdwarp.core.heterogeneity import weibull_mean, weibull_scale, weibull_strength, weibull_variance
from gpdwarp.kernels.material import hoek_brown_3d_index  # noqa: F401  (the function under test lives there)
from helpers import block, reference_positions, set_displacement


@pytest.mark.parametrize("omega", [5.0, 10.0, 20.0])
def test_weibull_samples_match_distribution(omega):
    """Mean and variance within 4 standard errors of their Gamma formulas, and a KS test at 1%."""
    n, scale = 20000, 200e6
    x = weibull_strength(n, omega, scale, seed=42)
    mean, var = weibull_mean(omega, scale), weibull_variance(omega, scale)
    assert abs(x.mean() - mean) < 4.0 * math.sqrt(var / n)
    # standard error of the sample variance ~ sqrt((mu4 - var^2) / n); with mu4 <= 5 var^2 for these shapes
    assert abs(x.var() - var) < 4.0 * math.sqrt(4.0 * var * var / n)
    assert stats.kstest(x / scale, stats.weibull_min(omega).cdf).pvalue > 0.01
    # PHYSICS.md: mean = 0.918, 0.951, 0.974 of the scale for omega = 5, 10, 20
    assert weibull_mean(omega, 1.0) == pytest.approx({5.0: 0.918, 10.0: 0.951, 20.0: 0.974}[omega], abs=5e-4)


def test_weibull_is_reproducible_from_seed():
    a = weibull_strength(1000, 10.0, 200e6, seed=7)
    np.testing.assert_array_equal(a, weibull_strength(1000, 10.0, 200e6, seed=7))
    assert not np.array_equal(a, weibull_strength(1000, 10.0, 200e6, seed=8))


@pytest.mark.parametrize("omega", [5.0, 20.0])
def test_volume_scaled_weibull_gives_a_volume_the_same_strength_at_every_spacing(omega):
    """Weakest link (strength_scaling = volume): the weakest particle of a 4 mm cube has the same
    distribution whether the cube holds 1 particle (dx 4 mm), 8 (dx 2 mm) or 64 (dx 1 mm), namely
    the Weibull law of scale sigma_0 (V_0 / V_cube)^(1 / omega). Two-sample KS tests between the
    spacings at 0.1% (20,000 cubes each: critical D = 1.95 sqrt(2 / 20000) = 0.0195) and a one-sample
    test against the analytic law; with the paper's per-particle draw (scaling none) the 64-particle
    cube's weakest is 64^(-1/omega) weaker (omega 20: 0.81), which the same test rejects."""
    cubes, side, v0, s0 = 20000, 4.0e-3, 1.2e-3**3, 200e6
    weakest = {}
    for k, per_side in enumerate((1, 2, 4)):
        dx, n = side / per_side, per_side**3
        scale = weibull_scale(s0, omega, "volume", dx**3, v0)
        assert scale == pytest.approx(s0 * (v0 / dx**3) ** (1.0 / omega), rel=1e-14)
        weakest[n] = weibull_strength(cubes * n, omega, scale, seed=100 + k).reshape(cubes, n).min(axis=1)
    cube_scale = s0 * (v0 / side**3) ** (1.0 / omega)
    for n in (1, 8, 64):
        assert stats.kstest(weakest[n] / cube_scale, stats.weibull_min(omega).cdf).pvalue > 0.001, n
        assert stats.ks_2samp(weakest[1], weakest[n]).statistic < 0.0195, n
    # the paper's draw: every particle from s0, so the 64-particle cube is weaker
    unscaled = weibull_strength(cubes * 64, omega, weibull_scale(s0, omega, "none", 1e-9, v0), seed=200)
    unscaled = unscaled.reshape(cubes, 64).min(axis=1)
    assert stats.ks_2samp(weakest[1] * (s0 / weibull_scale(s0, omega, "volume", side**3, v0)), unscaled).statistic > 0.1
    # at the reference volume the scaled draw is the paper's
    assert weibull_scale(s0, omega, "volume", v0, v0) == s0
    with pytest.raises(ValueError, match="strength scaling 'area'"):
        weibull_scale(s0, omega, "area", v0, v0)


def damaged_block(device, damaged_mask_fn, dx=2.0e-3, size=(0.026, 0.026, 0.026)):
    model, solver = block(size, dx, device, damage=True, damage_law="particle", release_time=0.0)
    X = reference_positions(model)
    damage = damaged_mask_fn(X).astype(np.int32)
    state = model.state()
    state.particle_damage.assign(damage)
    state.particle_damage_time.assign(np.where(damage != 0, 0.0, -1.0).astype(np.float32))
    return model, solver, state, X, damage != 0


def test_damaged_particle_is_traction_free_and_exerts_no_force(device):
    """A damaged particle in a uniformly strained block: zero stress, zero force on itself,
    and removing it leaves its neighbours' forces those of the intact patch (it exerts none)."""
    c = np.array([0.013, 0.013, 0.013])
    model, solver, state, X, dead = damaged_block(device, lambda X: np.linalg.norm(X - c, axis=1) < 1.0e-3)
    assert dead.sum() == 1
    A = np.diag([-1e-3, 2e-4, 2e-4])
    set_displacement(state, X @ A.T)
    solver.update_forces(state)
    assert np.all(state.particle_stress.numpy()[dead] == 0.0)
    assert np.all(state.particle_force.numpy()[dead] == 0.0)
    # intact particles anywhere, also next to the damaged one, still see the exact F (patch test):
    # their correction matrices were rebuilt without it. Round-off bound as in test_elastic_kernels.
    F = state.particle_deformation_gradient.numpy()[~dead]
    assert np.abs(F - (np.eye(3) + A)).max() / np.abs(A).max() < 1e-4
    # and their uniform stress is what a uniform strain gives, to float32 round-off
    sigma = state.particle_stress.numpy()[~dead]
    assert np.ptp(sigma[:, 0, 0]) < 1e-4 * np.abs(sigma[:, 0, 0]).max()


def test_neighbourhood_emptied_by_damage_gives_no_nan(device, rng):
    """Particles left with 0, 1, 2 or 3 intact neighbours: finite stress, force and motion."""
    def mask(X):
        dead = rng.random(len(X)) < 0.85  # most neighbourhoods keep only a few intact particles
        return dead

    model, solver, state, X, dead = damaged_block(device, mask, size=(0.016, 0.016, 0.016))
    counts = np.diff(model.neighbour_offsets.numpy())
    idx = model.neighbour_indices.numpy()
    intact_neighbours = np.array([np.sum(~dead[idx[o:o + c]]) for o, c in zip(model.neighbour_offsets.numpy()[:-1], counts)])
    assert set(range(4)) <= set(intact_neighbours[~dead].tolist())
    set_displacement(state, rng.normal(0.0, 2e-6, X.shape))
    b = model.state()
    dt = solver.stable_time_step()
    for _ in range(200):
        solver.step(state, b, dt)
        state, b = b, state
    for name in ("particle_stress", "particle_force", "particle_velocity", "particle_displacement"):
        assert np.isfinite(getattr(state, name).numpy()).all(), name
    # no runaway: velocities stay at the scale the 2 um noise sets (c_p * strain ~ 3687 * 1e-3 = 4 m/s)
    assert np.abs(state.particle_velocity.numpy()).max() < 20.0


@pytest.mark.parametrize("path, expected_mode", [("confined compression", 2), ("uniaxial tension", 1)])
def test_particle_fails_on_a_stress_path_where_the_criterion_says(device, path, expected_mode):
    """Homogeneous deformation ramps a small block along a stress path; every particle sees the
    same stress (patch test). The load at which the solver marks damage brackets the root of
    the criterion evaluated independently (float64 NumPy) on the solver's own Cauchy stress,
    to the bisection's resolution, and the mode is the one the criterion's rule gives."""
    nu = 0.21

    def strain(x):
        if path == "confined compression":  # lateral expansion held to 80% of Poisson's: s3 ~ 6% of s1
            return np.diag([0.8 * nu * x, -x, 0.8 * nu * x])
        return np.diag([x, -nu * x, -nu * x])  # uniaxial tension

    def trial(x):
        model, solver = block((0.010, 0.010, 0.010), 2.0e-3, device, damage=True, damage_law="particle",
                              release_time=0.0)
        state = model.state()
        set_displacement(state, reference_positions(model) @ strain(x).T)
        solver.update_forces(state)
        return state.particle_damage.numpy(), state.particle_stress.numpy()

    lo, hi = 0.0, 2e-2
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        damage, _ = trial(mid)
        if np.any(damage):
            hi = mid
        else:
            lo = mid
    damage, _ = trial(hi)
    # float32 round-off spreads the particles' stresses by ~1e-6: some fail at hi, all a hair above,
    # every one in the expected mode
    assert np.any(damage != 0) and np.all(damage[damage != 0] == expected_mode)
    damage, _ = trial(hi * (1.0 + 1e-4))
    assert np.all(damage == expected_mode)
    # the stress at the last intact load is inside the criterion, at the failing one outside
    for x, sign in ((lo, -1), (hi, +1)):
        model, solver = block((0.010, 0.010, 0.010), 2.0e-3, device, damage=False)
        state = model.state()
        set_displacement(state, reference_positions(model) @ strain(x).T)
        solver.update_forces(state)
        t = np.linalg.eigvalsh(state.particle_stress.numpy()[0].astype(np.float64))[::-1]
        s1, s2, s3 = -t[2], -t[1], -t[0]
        sc, m, s = 200e6, 25.0, 0.86
        tau = math.sqrt((s1 - s2) ** 2 + (s2 - s3) ** 2 + (s3 - s1) ** 2) / 3.0
        f = 4.5 * tau * tau / sc + 3.0 / (2.0 * math.sqrt(2.0)) * m * tau - m * 0.5 * (s1 + s3) - s * sc
        # within the bisection's resolution the index is ~0: allow 1e-4 sigma_c of float32 noise
        assert sign * f > -1e-4 * sc


def test_released_plane_cuts_every_pair_across_it_and_no_other(device):
    """A plane of released particles (x index 6 of a 13^3 block) must cut exactly the pairs
    whose ends lie on opposite sides of it (Gabriel test, kernels/correction.py): the two
    halves then share no bonded pair, and pairs within a half stay bonded."""
    dx = 2.0e-3
    model, solver, state, X, dead = damaged_block(device, lambda X: np.abs(X[:, 0] - 6.5 * dx) < 0.25 * dx)
    solver.update_forces(state)
    off = model.neighbour_offsets.numpy()
    idx = model.neighbour_indices.numpy()[: off[-1]]
    owner = np.repeat(np.arange(model.particle_count), np.diff(off))
    broken = solver.pair_broken.numpy()[: off[-1]] != 0
    live = ~dead[owner] & ~dead[idx]
    side = np.sign(X[:, 0] - 6.5 * dx)
    across = live & (side[owner] != side[idx])
    assert across.any()
    assert np.all(broken[across])
    assert not np.any(broken[live & ~across])


def _block_energy(model, state):
    """Every term of the ledger that a free block has (gpdwarp/core/energy.py), re-forming taken out."""
    from gpdwarp.core.energy import energies

    h = state.numpy()
    e = energies(model, h)
    return (e["kinetic_energy"] + e["strain_energy"] + e["viscous_dissipation"] + e["hourglass_dissipation"]
            + float(h["particle_damage_dissipation"].astype(np.float64).sum())
            - float(h["particle_reform_energy"].astype(np.float64).sum()))


@pytest.mark.parametrize("release_steps", [0, 4])
def test_failure_dissipates_the_strain_energy_the_particle_held(device, release_steps):
    """A weak particle at the centre of a uniformly strained, still block fails in the first step.
    Its traction release dissipates (State.particle_damage_dissipation, booked on the step path)
    the strain energy it held: psi V with psi = lambda/2 (tr E)^2 + mu E:E of the uniform
    Green-Lagrange strain E = A + A^T A / 2. Instantaneous release: all of it in that step, to
    float32 round-off (1e-5). Over 4 steps: the particle's strain moves while the others react to
    its release, by under 1% here (measured 0.8%), so 2% is asked.
    And the energy stays balanced: the block's total (kinetic, strain, dissipations, less the
    re-forming energy) changes, against the same block without the failure (whose free faces
    ring), by a small fraction of psi V: measured 1.8% (instantaneous), 2.1% (4 steps); 5% asked."""
    dx = 2.0e-3
    dt = None
    totals = {}
    for fails in (False, True):
        model, solver = block((0.026, 0.026, 0.026), dx, device, damage=True, damage_law="particle", release_time=0.0)
        X = reference_positions(model)
        centre = int(np.argmin(np.linalg.norm(X - 0.013, axis=1)))
        dt = solver.stable_time_step()
        if release_steps:
            solver = type(solver)(model, damage=True, damage_law="particle",
                                  release_time=release_steps * dt * (1 - 1e-6))
        # the centre fails at once (if it fails); the others never (the free faces ring as the block relaxes)
        sigma_c = np.full(model.particle_count, 1.0e15, dtype=np.float32)
        if fails:
            sigma_c[centre] = 1.0
        model.particle_sigma_c.assign(sigma_c)
        A = np.diag([-1e-3, 2e-4, 2e-4])
        a, b = model.state(), model.state()
        set_displacement(a, X @ A.T)
        solver.update_forces(a)
        start = _block_energy(model, a)
        for _ in range(release_steps + 6):
            solver.step(a, b, dt)
            a, b = b, a
        totals[fails] = _block_energy(model, a) - start
    E = A + 0.5 * A.T @ A
    mat = model.material
    psi = 0.5 * mat.lame_lambda * np.trace(E) ** 2 + mat.shear_modulus * np.sum(E * E)
    expected = psi * dx**3
    damage = a.particle_damage.numpy()
    assert damage[centre] != 0 and np.count_nonzero(damage) == 1
    dissipated = a.particle_damage_dissipation.numpy().astype(np.float64)
    assert np.count_nonzero(dissipated) == 1
    tolerance = 1e-5 if release_steps == 0 else 2e-2
    imbalance = (totals[True] - totals[False]) / expected
    print(f"release over {release_steps} steps: dissipated {dissipated[centre]:.6e} J, psi V {expected:.6e} J, "
          f"energy imbalance {imbalance:+.4f} psi V")
    assert dissipated[centre] == pytest.approx(expected, rel=tolerance)
    assert abs(imbalance) < 0.05


FRACTURE_ONLY_KERNELS = {
    "particle": {"compute_interaction_factor", "compute_energy_before_reform", "apply_particle_contact"},
    "fault": {"compute_stress_fault", "reform_energy", "apply_releases", "apply_particle_contact"},
}


@pytest.mark.parametrize("law", sorted(FRACTURE_ONLY_KERNELS))
def test_scene_without_damage_launches_no_damage_or_contact_kernel(device, monkeypatch, law):
    """A scene pays only for the physics it enables: an elastic solver never launches the
    damage law's kernels (interaction factor or the fault law's stress pass, energy booking, releases) or
    particle contact, while a fracture solver with a failed particle launches them all (the same
    steps, recorded through warp.launch)."""
    import warp as wp

    launched = []
    real_launch = wp.launch

    def recording_launch(kernel, *args, **kwargs):
        launched.append(kernel.key)
        return real_launch(kernel, *args, **kwargs)

    monkeypatch.setattr(wp, "launch", recording_launch)
    fracture_only = FRACTURE_ONLY_KERNELS[law]
    seen = {}
    for damage in (False, True):
        model, solver = block((0.012, 0.012, 0.012), 2.0e-3, device, damage=damage, damage_law=law)
        a, b = model.state(), model.state()
        if damage:
            d = np.zeros(model.particle_count, dtype=np.int32)
            d[model.particle_count // 2] = 1
            a.particle_damage.assign(d)
            solver.reset_caches(a)
        launched.clear()
        dt = solver.stable_time_step()
        for _ in range(3):
            solver.step(a, b, dt)
            a, b = b, a
        seen[damage] = set(launched)
    assert not (seen[False] & fracture_only), seen[False]
    assert fracture_only <= seen[True], seen[True]
