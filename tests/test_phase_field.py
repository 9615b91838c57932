"""The phase-field damage law (kernels/phasefield.py): its energy split, its damage profile, and
the notched bar in tension."""

import numpy as np
import pytest
import warp as wp

from gpdwarp import Material
from gpdwarp.parts.fracture import FractureProbe
from gpdwarp.kernels import phasefield as pf
from gpdwarp.kernels.material import saint_venant_kirchhoff_stress
from gpdwarp.studies.verification import notched_bar
from helpers import block, reference_positions

MAT = Material()


@wp.kernel
def _split(E: wp.array[wp.mat33], K: float, mu: float, lam: float, out: wp.array[wp.mat33], err: wp.array[float]):
    i = wp.tid()
    s_crack, s_kept, psi_I, psi_II, psi_minus = pf.split_stress(E[i], K, mu)
    svk = saint_venant_kirchhoff_stress(E[i], lam, mu)
    out[i] = s_crack + s_kept - svk
    err[i] = psi_I + psi_II + psi_minus - 0.5 * wp.ddot(svk, E[i])


def test_split_adds_up_to_the_intact_energy_and_stress(rng):
    """Amor's volumetric-deviatoric split: the cracked and the kept parts add up to the Saint
    Venant-Kirchhoff stress and energy for any strain, compressive or tensile (to float32
    round-off: 1e-6 of the stress scale, 1e-5 of the energy, which cancels terms)."""
    E = rng.normal(0.0, 1e-3, (200, 3, 3))
    E = 0.5 * (E + np.transpose(E, (0, 2, 1)))
    out = wp.zeros(200, dtype=wp.mat33)
    err = wp.zeros(200, dtype=float)
    wp.launch(_split, dim=200, inputs=[wp.array(E.astype(np.float32), dtype=wp.mat33), MAT.bulk_modulus,
                                       MAT.shear_modulus, MAT.lame_lambda], outputs=[out, err])
    scale = MAT.youngs_modulus * 1e-3
    assert np.abs(out.numpy()).max() < 1e-6 * scale * 10
    assert np.abs(err.numpy()).max() < 1e-5 * scale * 1e-3


def test_damage_profile_decays_over_the_length_scale():
    """A damage source on one layer of a block (a large driving force there, none elsewhere):
    Jacobi sweeps converge to the solution of d - l^2 lap d = (1 - d) H, which away from the source
    decays as exp(-|x| / l) (1D). The SPH Laplacian with h = 1.2 dx at l = dx gives a decay per
    layer of 0.372 and 0.368 on the first two layers (exp(-1) = 0.368); asserted within 10%, room
    for the lattice's discretisation error at one layer per l on other block sizes. The damage is
    symmetric about the source (to float32 sums in another order, 1e-4) and never exceeds 1."""
    dx = 1.0e-3
    model, solver = block((0.020, 0.006, 0.006), dx, "cpu", damage=True, damage_law="phasefield")
    X = reference_positions(model)
    layer = np.round(X[:, 0] / dx - 0.5).astype(int)
    interior = (np.round(X[:, 1] / dx - 0.5) == 3) & (np.round(X[:, 2] / dx - 0.5) == 3)
    H = np.where(layer == 10, 1.0e3, 0.0).astype(np.float32)
    solver.law.phase_driving.assign(H)
    for _ in range(100):
        pf.launch_phase_field(model, solver, solver.law)
    d = solver.law.phase_damage.numpy()
    profile = np.array([d[interior & (layer == k)].mean() for k in range(20)])
    assert profile[10] > 0.99 and profile.max() <= 1.0
    np.testing.assert_allclose(profile[11:15], profile[9:5:-1], rtol=1e-4)
    ratios = profile[12:14] / profile[11:13]
    print("decay per layer", np.round(ratios, 3), "exp(-dx/l) =", round(np.exp(-1.0), 3))
    assert np.all(np.abs(ratios / np.exp(-1.0) - 1.0) < 0.10)


def test_notched_bar_breaks_along_one_band():
    """The notched bar of gpdwarp.studies.verification in tension (500 us): the fully damaged particles
    (d >= 0.95) lie in a band around the notch plane, within 2 dx of it (measured at 2 mm: the four
    layers that face it), and the bar ends in two pieces of about half the mass (0.45 and 0.45;
    the band's particles are in neither). The energy dissipated is printed beside G_I x ligament,
    not asserted: the whole bar reaches its onset and carries some diffuse damage (measured
    87 mJ against 10.6 mJ, docs/fracture.md). Run at dx 2.5 mm, where it takes 60% of the time:
    80 particles in the band, pieces 0.458 and 0.438, 94.8 mJ (the pair and fault laws' bars stay at
    2 mm: at 2.5 mm their cracks leave the notch plane, a notch a quarter of the bar's 8 mm-thick
    lattice being two particles deep)."""
    r = notched_bar(damage_law="phasefield", dx=2.5e-3)
    model, solver, state, X = r["model"], r["solver"], r["state"], r["reference_positions"]
    d = solver.law.phase_damage.numpy()
    crack = d >= pf.CRACK_DAMAGE
    probe = FractureProbe(model, 1.0, damage_law="phasefield")
    pieces = probe.fragments({"particle_damage": state.particle_damage.numpy(), "phase_damage": d})
    shares = np.array(pieces["masses"]) / model.particle_mass_host.sum()
    print(f"crack particles {crack.sum()}, pieces {np.round(shares, 3).tolist()}, dissipated "
          f"{r['dissipated'] * 1e3:.1f} mJ, G_I x ligament {MAT.fracture_energy * 0.75 * 0.02 * 0.01 * 1e3:.1f} mJ")
    assert crack.any() and np.abs(X[crack, 0] - 0.030).max() <= 2.0 * model.dx
    assert pieces["count"] == 2 and np.all((shares > 0.4) & (shares < 0.5))


@pytest.mark.parametrize("speed", [2.0])
def test_phase_field_ucs_balances_its_energy(speed):
    """A coarse phase-field ucs run (dx 5 mm): the energy the damage frees is booked, so the
    ledger closes as for the other laws (the bound of tests/test_ucs_fracture.py, 6%)."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    s = Run(UCS({"dx": 5.0e-3, "speed": speed, "damage_law": "phasefield"}), None, quiet=True).execute()
    print({k: s[k] for k in ("peak_stress", "broken_pair_fraction", "fragments", "energy_balance_error_max")})
    assert s["status"] == "completed" and s["broken_pair_fraction"] > 0.0
    assert max(abs(s["energy_balance_error_min"]), abs(s["energy_balance_error_max"])) < 0.06
