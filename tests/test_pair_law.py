"""The pair damage law (kernels/pairs.py) on cases whose answer is known: its pair map and
geometric constants, the Hoek-Brown tension it uses, closed and open cracks, a single defect
in compression, a notched bar in tension, and the bond-graph fragments."""

import numpy as np
import pytest
import warp as wp

from gpdwarp import Material
from gpdwarp.parts.fragments import BondFragmentCounter
from gpdwarp.kernels import pairs as pair_kernels
from gpdwarp.kernels.facets import NO_FACET
from gpdwarp.kernels.pairs import FACET_MOMENT_DENSITY
from gpdwarp.run.runner import Run
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.studies.verification import notched_bar, single_defect
from helpers import block, reference_positions, set_displacement

MAT = Material()


def expanded_pairs(model):
    off = model.neighbour_offsets.numpy()
    owner = np.repeat(np.arange(model.particle_count), np.diff(off))
    return owner, model.neighbour_indices.numpy()[: model.pair_count].copy()


def test_pair_twin_is_the_reverse_pair():
    model, _ = block((0.010, 0.012, 0.008), 2.0e-3, "cpu")
    owner, idx = expanded_pairs(model)
    twin = model.pair_twin.numpy()[: model.pair_count]
    assert np.array_equal(owner[twin], idx) and np.array_equal(idx[twin], owner)
    assert np.array_equal(twin[twin], np.arange(model.pair_count))


def test_facet_moment_density_is_that_of_the_lattice():
    """FACET_MOMENT_DENSITY, the pair moments per unit crack area that share out the fracture
    energy, against a direct sum over the pairs crossing planes of four orientations through the
    middle of a 12^3 block (the interior, 3 dx around the axis). Normal moments 0.50-0.54 and
    tangential 0.38-0.49 per dx^2 over the orientations: the constants are their middles, so a
    crack's energy is right to 6% (normal) and 16% (tangential) whatever its orientation."""
    dx = 1.0
    model, _ = block((12 * dx,) * 3, dx, "cpu")
    X = reference_positions(model)
    owner, idx = expanded_pairs(model)
    g = model.pair_gradient.numpy()[: model.pair_count].astype(np.float64)
    for n in (np.array([1.0, 0, 0]), np.array([1.0, 1, 0]) / np.sqrt(2), np.ones(3) / np.sqrt(3),
              np.array([0.966, 0.0, 0.259])):
        c = X.mean(axis=0) + 0.25 * dx * n
        sa, sb = (X[owner] - c) @ n, (X[idx] - c) @ n
        cross = (sa < 0) & (sb > 0)
        t = np.where(cross, sa / np.where(cross, sa - sb, 1.0), 0.0)
        r = X[owner] + t[:, None] * (X[idx] - X[owner]) - c
        r -= np.outer(r @ n, n)
        sel = cross & (np.linalg.norm(r, axis=1) < 3 * dx)
        area = np.pi * 9 * dx * dx
        Xji = X[idx] - X[owner]
        normal = ((Xji @ n) * (g @ n))[sel].sum() / area
        tangential = np.einsum("ij,ij->i", Xji, g)[sel].sum() / area - normal
        assert normal == pytest.approx(FACET_MOMENT_DENSITY[0], rel=0.06), (n, normal)
        assert tangential == pytest.approx(FACET_MOMENT_DENSITY[1], rel=0.16), (n, tangential)


@wp.kernel
def _tensile_capacity(s1: wp.array[float], sigma_c: float, m: float, s: float, out: wp.array[float]):
    i = wp.tid()
    out[i] = pair_kernels.tensile_capacity(s1[i], sigma_c, m, s)


def test_tensile_capacity_is_the_hoek_brown_root():
    """At zero compression the uniaxial tensile strength (6.871 MPa, PHYSICS.md s.3); under a
    compression s1 along the facet the s3 < 0 that satisfies (s1 - s3)^2 = m sigma_c s3 + s
    sigma_c^2 (3.57 MPa at 125 MPa), against that root in float64. The kernel's float32 root
    cancels two terms of ~5000 sigma_c: 1e-3 relative covers it."""
    s1 = np.array([0.0, 50e6, 125e6, 180e6], np.float32)
    out = wp.zeros(len(s1), dtype=float)
    wp.launch(_tensile_capacity, dim=len(s1), inputs=[wp.array(s1), MAT.sigma_c, MAT.hb_m, MAT.hb_s], outputs=[out])
    t = out.numpy().astype(np.float64)
    assert t[0] == pytest.approx(MAT.uniaxial_tensile_strength, rel=1e-3)
    s1d = s1.astype(np.float64)
    b = 2.0 * s1d + MAT.hb_m * MAT.sigma_c
    root = 0.5 * (b - np.sqrt(b * b - 4.0 * (s1d**2 - MAT.hb_s * MAT.sigma_c**2)))  # the s3 < 0 root
    np.testing.assert_allclose((s1d - root) ** 2, MAT.hb_m * MAT.sigma_c * root + MAT.hb_s * MAT.sigma_c**2, rtol=1e-9)
    np.testing.assert_allclose(t, -root, rtol=1e-3)
    assert t[2] == pytest.approx(3.57e6, rel=0.01)
    assert np.all(np.diff(t) < 0)


def cut_block(normal_axis: int = 0):
    """A 12 mm cube, pair law, with every pair crossing its mid-plane (normal along
    `normal_axis`) broken by hand: a through crack whose faces start in contact."""
    dx = 2.0e-3
    model, solver = block((0.012, 0.012, 0.012), dx, "cpu", damage=True, damage_law="pair")
    X = reference_positions(model)
    owner, idx = expanded_pairs(model)
    mid = 0.006
    cross = (X[owner, normal_axis] - mid) * (X[idx, normal_axis] - mid) < 0
    n = np.zeros(3)
    n[normal_axis] = 1.0
    solver.law.break_pairs(np.flatnonzero(cross), facet=0, normal=n)
    return model, solver, X, X[:, normal_axis] < mid


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_closed_crack_carries_compression_and_open_crack_nothing(sign):
    """A uniform strain eps along the crack normal, sign -1 compressive (the crack closed) or +1
    tensile (open), in the cut cube and in an intact one. Closed: the broken pairs keep their
    normal part in full, so every particle's stress is the intact one (float32 round-off, 1e-5
    of the largest). Open: the crack carries nothing: the forces on one half sum to zero (to
    1e-4 of the intact half's), while in the intact cube they sum to the section's traction."""
    eps = sign * 1.0e-4
    model, solver, X, left = cut_block()
    intact_model, intact_solver = block((0.012, 0.012, 0.012), 2.0e-3, "cpu", damage=True, damage_law="pair")
    u = np.zeros_like(X)
    u[:, 0] = eps * (X[:, 0] - 0.006)
    results = []
    for m, s in ((model, solver), (intact_model, intact_solver)):
        state = m.state()
        set_displacement(state, u)
        s.update_forces(state)
        results.append((state.particle_stress.numpy().astype(np.float64), state.particle_force.numpy().astype(np.float64)))
    (sig_cut, f_cut), (sig_intact, f_intact) = results
    scale = np.abs(sig_intact).max()
    section = abs(f_intact[left, 0].sum())
    assert section > 0.2 * abs(eps) * MAT.youngs_modulus * 0.012**2  # the intact section is loaded
    if sign < 0:
        assert np.abs(sig_cut - sig_intact).max() < 1e-5 * scale
    else:
        assert abs(f_cut[left, 0].sum()) < 1e-4 * section


# The single defect at dx 3 mm (20 x 17 x 7 particles): the pore is one particle, so its size scales
# with dx and the answer (arrest or runaway, in units of dx) does not depend on the scale. Measured
# at 3 mm: pair law 3 facets within 1.0 dx at 94.0 MPa; particle law 1506 failed by 19.8 MPa, up to
# 11.4 dx away; at 2 mm 3 facets within 1.0 dx and more than 500 failed by 41.5 MPa, 13.7 dx away.
# The bounds (5 dx, 500 failures, 60 MPa) keep their margins at both spacings.
DEFECT_DX = 3.0e-3


def test_single_defect_arrests_under_the_pair_law():
    """The known answer for a pore in compression (Sammis and Ashby 1986): short cracks from its
    poles that arrest. Loaded to 50% of the homogeneous prism's strength (92 MPa of 185), the pair
    law's damage stays within 5 dx of the pore (it stays arrested to 150 MPa, 19 facets within
    2.8 dx at dx 2 mm, docs/experiments/damage_laws.md)."""
    r = single_defect("pair", 92.0e6, dx=DEFECT_DX)
    stress, failed, distance, solver = r["stress"], r["failed"], r["distance"], r["solver"]
    broken = np.count_nonzero(solver.law.pair_softening.numpy()[: solver.model.pair_count] >= 1.0)
    print(f"pair law at {stress / 1e6:.1f} MPa: {failed.sum()} particles with a facet, farthest "
          f"{distance[failed].max():.1f} dx, {broken} listed pair entries broken")
    assert stress >= 92.0e6 and distance[failed].max() <= 5.0


def test_single_defect_cascades_under_the_particle_law():
    """The pore of the test above under the particle law: a traction-free cavity puts 0.52 sigma of
    hoop tension at its poles (Goodier), above the 6.9 MPa tensile strength from 13 MPa of load, and
    the failure runs away. Asserted: more than 500 failed, 5 dx and more away, before 60 MPa, well
    under the 92 MPa of the pair law's check."""
    r = single_defect("particle", 92.0e6, dx=DEFECT_DX)
    stress, failed, distance = r["stress"], r["failed"], r["distance"]
    print(f"particle law at {stress / 1e6:.1f} MPa: {failed.sum()} failed, farthest {distance[failed].max():.1f} dx")
    assert failed.sum() > 500 and stress < 60.0e6 and distance[failed].max() > 5.0


def test_notched_bar_breaks_along_one_mode_I_crack():
    """One crack from the notch tip through the ligament, normal to the pull: the bar ends in two
    pieces of about half the mass each (the bond graph, pieces of >= 10 particles), and the pairs
    broken lie on the notch plane (measured at 500 us: 705 pairs broken, all of them across it,
    the two halves 0.50 and 0.50 of the mass). Asserted: 2 pieces, each 40-60% of the mass (the notch is at mid-length; the clamped
    layers are 2 of 30); 90% of the broken pairs cross the notch plane x = 30 mm; the crack's
    facets are tensile. The energy the crack dissipated is printed beside G_I x ligament, not
    asserted: the weight changes free less than the budget (docs/fracture.md, 'The pair law')."""
    r = notched_bar()
    model, solver, state, dissipated, X = r["model"], r["solver"], r["state"], r["dissipated"], r["reference_positions"]
    q = solver.law.pair_softening.numpy()[: model.pair_count]
    owner, idx = expanded_pairs(model)
    broken = q >= 1.0
    crosses = (X[owner, 0] - 0.030) * (X[idx, 0] - 0.030) < 0
    pieces = BondFragmentCounter(model)(q)
    shares = np.array(pieces["masses"]) / model.particle_mass_host.sum()
    facets = state.particle_damage.numpy()
    ligament = 0.75 * 0.020 * 0.010
    print(f"broken pairs {broken.sum() // 2}, of them across the notch plane {np.mean(crosses[broken]):.2f}; "
          f"pieces {pieces['count']} {np.round(shares, 3).tolist()}; dissipated {dissipated * 1e3:.2f} mJ, "
          f"G_I x ligament {MAT.fracture_energy * ligament * 1e3:.2f} mJ")
    assert pieces["count"] == 2 and np.all((shares > 0.4) & (shares < 0.6))
    assert np.mean(crosses[broken]) >= 0.9
    assert np.all(facets[facets != 0] == 1)


def test_bond_fragments_are_components_over_unbroken_pairs():
    """A 12 mm cube cut through its mid-plane by broken pairs is two fragments of half the mass;
    a particle whose every pair is broken as well is debris below the 10-particle minimum, and a
    fragment of one particle from a minimum of 1. Pairs whose cohesion is not spent (q < 1) bind."""
    model, solver, X, left = cut_block(normal_axis=1)
    q = solver.law.pair_softening.numpy()[: model.pair_count].copy()
    counter = BondFragmentCounter(model)
    two = counter(q)
    assert two["count"] == 2
    np.testing.assert_allclose(two["masses"], 0.5 * model.particle_mass_host.sum(), rtol=1e-12)
    assert np.array_equal(two["labels"][left] == two["labels"][left][0], np.ones(left.sum(), bool))
    owner, idx = expanded_pairs(model)
    loner = int(np.flatnonzero(left)[0])
    q[(owner == loner) | (idx == loner)] = 1.0
    three = counter(q)
    assert three["count"] == 2 and three["labels"][loner] == -1
    assert three["counts_by_min_size"]["1_particles"] == 3
    q[:] = 0.99
    assert counter(q)["count"] == 1


def test_pair_law_run_writes_crack_points_and_fractional_damage(tmp_path):
    """A coarse pair-law ucs run (dx 5 mm, 20 m/s): every frame has its cracks_NNNNNN.vtu with one
    point per broken pair (each pair once) at its midpoint, unit facet normals and modes 1 or 2;
    the particle frames carry damage as a broken fraction in [0, 1]; cracks.pvd lists them."""
    import meshio

    out = tmp_path / "run"
    run = Run(UCS({"dx": 5.0e-3, "speed": 20.0, "damage_law": "pair"}), out, quiet=True)
    summary = run.execute()
    assert summary["damage_law"] == "pair" and 0.0 < summary["broken_pair_fraction"] < 1.0
    frames = sorted((out / "frames").glob("frame_*.vtu"))
    cracks = sorted((out / "frames").glob("cracks_*.vtu"))
    assert len(cracks) == len(frames) and (out / "cracks.pvd").is_file()
    last = meshio.read(cracks[-1])
    q = run.solver.law.pair_softening.numpy()[: run.model.pair_count]
    assert len(last.points) == np.count_nonzero(q >= 1.0) // 2 > 0
    np.testing.assert_allclose(np.linalg.norm(last.point_data["normal"], axis=1), 1.0, rtol=1e-5)
    assert set(np.unique(last.point_data["mode"])) <= {1, 2}
    damage = meshio.read(frames[-1]).point_data["damage"]
    assert damage.min() >= 0.0 and damage.max() <= 1.0 and 0.0 < damage.mean() < 1.0
    assert not np.any(solver_pairs_unassigned_but_broken(run.solver))


def solver_pairs_unassigned_but_broken(solver):
    p = solver.model.pair_count
    return (solver.law.pair_softening.numpy()[:p] > 0) & (solver.law.pair_facet.numpy()[:p] == NO_FACET)
