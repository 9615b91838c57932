"""Notched semi-circular bend: specimen shapes, rigid-cylinder contact, crack tracking and the nscb scene.

The end-to-end runs use dx = 2.5 mm (1232 particles, 1-2 s each): the notch is two cells deep
and one wide, the ligament eight cells long. What they must show is the paper's qualitative
picture (PHYSICS.md s.5): the crack starts at the notch tip, runs along the ligament towards
the loading point no faster than the Rayleigh wave, and the disc splits in two halves. Three
Weibull seeds, since a single heterogeneous specimen is one draw, in two set-ups: between split
Hopkinson bars under the fault law's linear release (`release = linear`: the scene's defaults but the
release) and the rigid head under the particle law. The scene as it comes (the crack band, at dx 1 mm)
splits the disc (test_the_scene_as_it_comes_splits_the_disc_into_two_halves_from_the_notch_tip), and so it does
at 1.5 mm and at this spacing (test_the_default_law_splits_the_disc_at_coarser_spacings), under `mode_rule =
strength` too (test_the_strength_mode_rule_splits_the_coarse_disc).
"""

import math

import numpy as np
import pytest

from gpdwarp.parts.crack import CrackTracker
from gpdwarp.core.geometry import cylinder, disc, lattice_notch, semicircular_disc
from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.core.material import Material
from gpdwarp.core.model import PLANE_PENALTY_FACTOR, Cylinder, ModelBuilder
from gpdwarp.run.runner import Run
from gpdwarp.scenarios.nscb import NOTCH_LENGTH, NSCB

DX = 2.5e-3
SEEDS = (1, 2, 3)


# ----------------------------------------------------------------------------- shapes


def test_semicircular_disc_volume_symmetry_and_notch():
    dx, R, T = 1.0e-3, 0.025, 0.010
    X = semicircular_disc(2 * R, T, dx, NOTCH_LENGTH, 1.0e-3)
    a, w = lattice_notch(NOTCH_LENGTH, 1.0e-3, dx)
    assert (a, w) == pytest.approx((5.0e-3, 1.0e-3))
    exact = (0.5 * math.pi * R * R - a * w) * T
    # cells are kept by their centre: only those cut by the curved edge (a band of width dx along
    # the arc pi R) can be mis-assigned, and their errors largely cancel; half the band bounds it
    assert abs(len(X) * dx**3 - exact) < 0.5 * math.pi * R * dx * T
    xy = {(round(x / dx, 3), round(y / dx, 3)) for x, y in X[:, :2]}
    assert xy == {(-x, y) for x, y in xy}  # mirror-symmetric about the notch plane x = 0
    in_notch = (np.abs(X[:, 0]) < 0.5 * w) & (X[:, 1] < a)
    assert not in_notch.any()
    assert np.any((np.abs(X[:, 0]) < 0.5 * w) & (np.abs(X[:, 1] - (a + 0.5 * dx)) < 1e-9))  # rock right above the tip


@pytest.mark.parametrize("shape", ["disc", "cylinder"])
def test_disc_and_cylinder_volumes(shape):
    dx, D, L = 1.0e-3, 0.030, 0.006
    X = disc(D, L, dx) if shape == "disc" else cylinder(D, L, dx, axis=1)
    exact = 0.25 * math.pi * D * D * L
    assert abs(len(X) * dx**3 - exact) < 0.5 * math.pi * D * dx * L  # same staircase bound as above
    axial = 2 if shape == "disc" else 1
    assert X[:, axial].min() == pytest.approx(0.5 * dx) and X[:, axial].max() == pytest.approx(L - 0.5 * dx)


def nscb_model(dx=DX, **params):
    scene = NSCB({"dx": dx, **params})
    model, _ = scene.build("cpu")
    return scene, model


def test_notch_slit_severs_exactly_the_pairs_across_the_notch():
    """A one-cell notch leaves a gap of 2 dx between centres, inside the kernel support 2.4 dx:
    without the slit the two notch faces would stay bonded."""
    scene, model = nscb_model(dx=1.0e-3, thickness=0.004)
    X = model.reference_positions_host.astype(np.float64)
    off = model.neighbour_offsets.numpy()
    i = np.repeat(np.arange(model.particle_count), np.diff(off))
    j = model.neighbour_indices.numpy()[: off[-1]]
    crossing = X[i, 0] * X[j, 0] < 0.0
    y_cross = X[i, 1] + (X[j, 1] - X[i, 1]) * X[i, 0] / (X[i, 0] - X[j, 0] + 1e-300)
    a = scene.nscb.notch[0]
    assert not np.any(crossing & (y_cross < a + 1e-9)), "a pair still reaches across the notch"
    assert np.any(crossing & (y_cross > a + 0.5 * model.dx)), "the ligament above the tip must stay bonded"


# ----------------------------------------------------------------------------- cylinder contact


def test_cylinder_contact_penalty_reaction_friction_and_work(device):
    """One particle pressed by g into a fixed pin and into a pin sliding past it along x.

    Normal force k g along the pin's radial direction, to the float32 rounding of the positions
    (two ulp of the 2.5 mm axis-to-particle distance, 0.5 nm, times k: 0.15 N of 314 N); friction
    mu f_n against the sliding while m |v_t| / dt exceeds it; the sliding pin's work f . v dt."""
    dx, g, mu, v = 1.0e-3, 1.0e-6, 0.3, 2.0
    builder = ModelBuilder(Material(), dx)
    builder.add_particles(np.array([[0.0, 0.0, 0.0], [0.02, 0.0, 0.0]]))  # 20 dx apart: no neighbours
    R = 2.0e-3
    builder.add_cylinder(Cylinder("fixed", (0.0, -(R + 0.5 * dx) + g, 0.0), (0.0, 0.0, 3.0), R))
    builder.add_cylinder(Cylinder("sliding", (0.02, (R + 0.5 * dx) - g, 0.0), (0.0, 0.0, 1.0), R,
                                  velocity=(v, 0.0, 0.0), friction=mu))
    model = builder.finalize(device)
    state = model.state()
    dt = 1.0e-8
    contact_kernels.launch_cylinder_contact(model, state, 0.0, dt)
    f = state.particle_force.numpy().astype(np.float64)
    per_pin = state.cylinder_force.numpy().astype(np.float64)
    k = PLANE_PENALTY_FACTOR * model.material.youngs_modulus * dx
    gap = g - (0.5 * dx - model.particle_radius)  # the contact radius is a hair under dx / 2
    fn = k * gap
    tol = 2.0 * k * float(np.spacing(np.float32(R + dx)))
    assert f[0] == pytest.approx([0.0, fn, 0.0], abs=tol)
    assert per_pin[0, 0] == pytest.approx(f[0], rel=1e-6)
    assert np.all(per_pin[0, 1] == 0.0) and np.all(per_pin[1, 0] == 0.0)
    # the sliding pin pushes particle 1 down and drags it along +x with mu f_n (m |v_t| / dt = 530 N >> mu f_n)
    assert f[1] == pytest.approx([mu * fn, -fn, 0.0], abs=tol)
    work = state.particle_external_work.numpy().astype(np.float64)
    assert work[0] == 0.0 and work[1] == pytest.approx(f[1, 0] * v * dt, rel=1e-6)


def test_cylinder_friction_is_capped_by_sticking(device):
    """With a long step the friction that would reverse the sliding within it is capped at m |v_t| / dt."""
    dx, g, mu, v, dt = 1.0e-3, 1.0e-6, 1.0, 1.0e-3, 1.0e-5
    builder = ModelBuilder(Material(), dx)
    builder.add_particles(np.array([[0.0, 0.0, 0.0]]))
    R = 2.0e-3
    builder.add_cylinder(Cylinder("pin", (0.0, -(R + 0.5 * dx) + g, 0.0), (0.0, 0.0, 1.0), R, friction=mu))
    model = builder.finalize(device)
    state = model.state()
    state.particle_velocity.assign(np.array([[v, 0.0, 0.0]], np.float32))
    contact_kernels.launch_cylinder_contact(model, state, 0.0, dt)
    f = state.particle_force.numpy()[0].astype(np.float64)
    cap = model.particle_mass_host[0] * v / dt
    assert cap < mu * f[1]  # the cap is what binds in this set-up
    assert f[0] == pytest.approx(-cap, rel=1e-4)


# ----------------------------------------------------------------------------- crack tracking


def test_crack_tracker_follows_the_connected_damage_only():
    """A damaged column from the notch tip up to y = 15 mm is a 10 mm crack (lattice rows at
    (k + 1/2) dx: the top damaged row is at 13.75 mm, 8.75 mm past the tip); a damaged blob by a
    support, not linked to it, does not count; once linked it moves the tip only if it lies
    farther along the ligament."""
    scene, model = nscb_model()
    X = model.reference_positions_host.astype(np.float64)
    tip = scene.nscb.notch_tip
    tracker = CrackTracker(model, tip)
    damage = np.zeros(model.particle_count, np.int32)
    column = (np.abs(X[:, 0]) < 0.5 * DX) & (X[:, 1] > tip[1]) & (X[:, 1] < 0.015)
    blob = np.linalg.norm(X[:, :2] - np.array([-0.016, 0.004]), axis=1) < 2.0 * DX
    damage[column | blob] = 1
    host = {"particle_damage": damage, "particle_damage_time": np.where(damage != 0, 1e-5, -1.0)}
    row = tracker.measure(host, 1e-5)
    assert row["crack_tip_position"] == pytest.approx(0.01375 - tip[1], abs=1e-9)
    assert abs(row["crack_tip_x"]) < 0.5 * DX
    assert tracker.initiation(host)["crack_initiation_time"] == pytest.approx(1e-5)


# ----------------------------------------------------------------------------- the scene, end to end


SETUPS = {"between bars, route (a)": {"release": "linear"},
          "rigid head, particle law": {"loading": "platen", "damage_law": "particle"}}


@pytest.fixture(scope="module")
def runs():
    """(set-up, run, summary) for each set-up and seed."""
    out = []
    for setup, params in SETUPS.items():
        for seed in SEEDS:
            run = Run(NSCB({"dx": DX, "seed": seed, **params}), None, quiet=True)
            out.append((setup, run, run.execute()))
    return out


def test_crack_initiates_at_the_notch_tip(runs):
    """The first particles to fail lie within two spacings of the notch tip: the cells next to the
    tip corner are at 0.5-1.1 dx, the next ring within 2 dx; the pins and the head are >= 14 mm away."""
    for setup, run, s in runs:
        assert s["first_damage_distance_from_tip"] <= 2.0 * DX + 1e-9
        assert s["crack_initiation_time"] == pytest.approx(s["first_damage_time"])


def test_crack_speed_stays_below_the_rayleigh_speed(runs):
    """Every sampled crack speed is below c_R = 2039 m/s, the limit of a running crack; the traction
    release over dx / c_R lets damage hop at most one particle per dx / c_R. The sampled speed is
    resolved to dx / W = 500 m/s here, and the largest seen is ~1400 m/s, so no tolerance is added."""
    c_r = Material().rayleigh_wave_speed
    for setup, run, s in runs:
        speeds = np.array([r["crack_speed"] for r in run.history])
        assert speeds.max() < c_r
        assert s["peak_crack_speed"] > 0.0  # the crack did run


def test_crack_runs_along_the_ligament_to_the_loading_point(runs):
    """The crack tip stays on the ligament (|x| <= 2 dx: one cell either side of the notch column
    and the next) until it is within 2 dx of the loaded edge, and it gets there."""
    for setup, run, s in runs:
        assert s["crack_crossing_time"] is not None and s["crack_crossing_time"] > s["crack_initiation_time"]
        on_way = [r for r in run.history if 0.0 < r["crack_tip_position"] < s["ligament_length"] - 2.0 * DX]
        assert on_way and max(abs(r["crack_tip_x"]) for r in on_way) <= 2.0 * DX + 1e-9


def test_disc_splits_in_two_halves(runs):
    """Exactly two fragments at the end, one on each side of the notch plane, each at least 10% of
    the disc: halves, not debris (fragments count components of >= 1%)."""
    for setup, run, s in runs:
        assert s["stopped"] == "answered" and s["fragments"] == 2
        labels = run.scene.fragment_ids(run.model, run.host())
        x = run.model.reference_positions_host[:, 0]
        centroids = [x[labels == k].mean() for k in (0, 1)]
        assert centroids[0] * centroids[1] < 0.0
        assert min(np.sum(labels == k) for k in (0, 1)) >= 0.1 * run.model.particle_count


def test_a_chip_is_not_the_split():
    """The run stops, and split_time is read, once two fragments hold SPLIT_SHARE (10%) of the disc each: a
    fragment of a few particles breaking off at the head or a pin (the bond graph counts fragments from 10
    particles, 0.05% of the default disc) before the disc splits does not end the run. A history with a chip at 10 us and the halves
    at 20 us: split at 20 us, done 5 us later with settle_time 5 us."""
    scene = NSCB({"settle_time": 5.0e-6})
    history = [{"time": 0.0, "fragments": 1.0, "split_pieces": 1.0},
               {"time": 10.0e-6, "fragments": 2.0, "split_pieces": 1.0},
               {"time": 20.0e-6, "fragments": 3.0, "split_pieces": 2.0}]
    assert not scene.done(history[:2])
    assert scene._split_times(history) == [20.0e-6]
    assert not scene.done(history)
    assert scene.done(history + [{"time": 25.0e-6, "fragments": 3.0, "split_pieces": 2.0}])
    # a history written before split_pieces (a restart) reads its fragment count
    assert scene._split_times([{"time": 1.0e-6, "fragments": 2.0}]) == [1.0e-6]


def split_from_the_notch_tip(run, s) -> None:
    """The asserts of a split NSCB: the first failure within 2 dx of the notch tip and the failures of its first
    2 us within 3 dx of it tensile (a mode I crack: the notch tip in Griffith's tensile regime); the split
    answered before the 300 us cap, into two pieces of at least 40% of the disc each, one on either side of the
    notch plane; the ledger within 2% (the project's bound on every run)."""
    host = run.host()
    dx, disc = run.model.dx, s["particles"] * run.model.dx**3
    t0 = s["first_damage_time"]
    code, when = host["particle_damage"], host["particle_damage_time"]
    first = (code != 0) & (when <= t0 + 2.0e-6) & (run.scene.crack.distance <= 3.0 * dx)
    halves = [v for v in s["fragment_volumes"] if v >= 0.40 * disc]
    print(f"dx {dx * 1e3:g} mm: first failure {s['first_damage_distance_from_tip'] * 1e3:.2f} mm from the tip at "
          f"{t0 * 1e6:.1f} us, {first.sum()} in its first 2 us, {np.count_nonzero(code[first] == 1)} tensile; split at "
          f"{(s['split_time'] or 0) * 1e6:.1f} us, pieces {np.round(np.sort(s['fragment_volumes'])[::-1] / disc, 3)}, "
          f"failed {s['damaged_fraction']:.3f}, ledger {100 * s['energy_balance_error_min']:+.2f}.."
          f"{100 * s['energy_balance_error_max']:+.2f}%")
    assert s["first_damage_distance_from_tip"] <= 2.0 * dx
    assert first.any() and np.all(code[first] == 1)
    assert s["stopped"] == "answered" and s["split_time"] is not None and len(halves) == 2
    labels = run.scene.fragment_ids(run.model, host)
    x = run.model.reference_positions_host[:, 0]
    big = [k for k in np.unique(labels[labels >= 0]) if np.sum(labels == k) * dx**3 >= 0.40 * disc]
    assert len(big) == 2 and x[labels == big[0]].mean() * x[labels == big[1]].mean() < 0.0
    assert abs(s["energy_balance_error_max"]) < 0.02 and abs(s["energy_balance_error_min"]) < 0.02


def test_the_scene_as_it_comes_splits_the_disc_into_two_halves_from_the_notch_tip():
    """`gpdwarp run nscb` at its defaults: the crack band between split Hopkinson bars at dx 1 mm (19440
    particles, about 1600 steps to the split, which stops the run; 2 minutes on one core, the suite's
    longest test). Measured: the first failure 0.5 mm (half a spacing) from the notch tip at 20.5 us, the
    failures of its first 2 us within 3 dx of the tip all tensile, the crack across the ligament at 89 us,
    two halves of 46.1 and 45.5% of the disc at 130 us, 12.9% of the particles failed, the ledger within
    +0.10..+0.29% (before band cracks could be overtaken, kernels/fault.py overtake_band: the split at 202 us,
    18.8% failed). Asserted: split_from_the_notch_tip, and at most 25% failed (the band's damage beside the
    crack, against the rigid head's 39%)."""
    run = Run(NSCB({}), None, quiet=True)
    s = run.execute()
    split_from_the_notch_tip(run, s)
    assert s["damaged_fraction"] <= 0.25


@pytest.mark.parametrize("dx", [1.5e-3, DX])
def test_the_default_law_splits_the_disc_at_coarser_spacings(dx):
    """The scene's defaults at dx 1.5 and 2.5 mm, seed 1: split_from_the_notch_tip, and at most 30% of the
    particles failed. Measured: at 1.5 mm halves of 43.6 and 43.3% at 105 us, 18.6% failed; at 2.5 mm halves
    of 42.8 and 41.5% at 139 us, 25.0% failed (seed 2: 42.8 / 41.4%, 25.3%; seed 3: 40.0 / 39.0% at 188 us
    with 57% failed: two partly softened band cracks in the top rows hold the halves at zero load until the
    disc is loaded again at 175 us, docs/fracture.md, "Overtaken band cracks"). Before band cracks
    could be overtaken (kernels/fault.py overtake_band) neither coarser disc split: the last row under the head,
    cracked along y by the waves before the ligament's crack came, carried 8.7-27 MPa across x (1.2-3.8 times
    its tensile strength) at d 0.06-0.88 and held the halves together to the 300 us cap (one piece of 88% at
    1.5 mm, 69% with 86% cracked at 2.5 mm). The 30% bound: the coarse lattice's band damage beside the crack,
    twice the dx 1 mm disc's 13%, with margin for the seed-1 run's 25%."""
    run = Run(NSCB({"dx": dx, "seed": 1}), None, quiet=True)
    s = run.execute()
    split_from_the_notch_tip(run, s)
    assert s["damaged_fraction"] <= 0.30


def test_the_strength_mode_rule_splits_the_coarse_disc():
    """The scene's defaults but `mode_rule = strength` (a failure whose tension reaches the tensile strength is
    tensile; kernels/fault.py, step 2) at dx 2.5 mm, seed 1: split_from_the_notch_tip. Measured: the same run as
    the default's to the digit (halves of 42.8 and 41.5% at 139 us, 25.0% failed): the NSCB's failures lie in
    Griffith's tensile regime (docs/fracture.md, "The mode in tension")."""
    run = Run(NSCB({"dx": DX, "seed": 1, "mode_rule": "strength"}), None, quiet=True)
    s = run.execute()
    split_from_the_notch_tip(run, s)


def test_head_force_rises_peaks_and_drops(runs):
    """On the rigid head the head force peaks before the crack reaches the loaded edge and has fallen
    below half its peak by the split: a split disc carries no load (the 50% margin is far from the
    measured ~10%). Between bars it need not: the incident bar's end goes on pushing the two halves
    apart against the pins after the crossing (measured at dx 2.5 mm: the peak at 45.6, 45.6, 59.8 us
    against crossings at 50.9, 51.3, 50.4 us, and 49%, 54%, 71% of the peak at the split), so there
    only the finite displacements are asserted."""
    for setup, run, s in runs:
        assert np.isfinite(run.host()["particle_displacement"]).all()
        if setup == "between bars, route (a)":
            continue
        assert s["peak_head_force"] > 0.0 and s["peak_head_force_time"] < s["crack_crossing_time"]
        assert run.history[-1]["head_force"] < 0.5 * s["peak_head_force"]
        assert np.isfinite(run.host()["particle_displacement"]).all()


def test_rigid_body_reactions_balance_the_momentum_of_the_disc():
    """The recorded reactions are all the external force on the disc: internal pair forces are
    antisymmetric, so with velocity Verlet P_y(n+1) - P_y(n) = dt/2 (F(n) + F(n+1)), F = supports - head,
    exactly but for float32 round-off of the internal-force cancellation (~eps x sum of |pair
    force| ~ 0.1 N a step against kN reactions, 1e-4, of random sign), hence 1e-4 of the impulse
    (measured: 1e-7). 60 steps: the loading up to 12 us, the first P-wave at the pins (8 us) included."""
    run = Run(NSCB({"dx": DX}), None, quiet=True)
    model, solver, probe = run.model, run.solver, run.scene.nscb.probe
    a, b = run.state, run.state_next
    solver.update_forces(a)
    mass = model.particle_mass_host

    def net_force_and_momentum(state):
        host = state.numpy()
        row = probe.measure(model, host, state.time)
        return row["support_force"] - row["head_force"], float(np.sum(mass * host["particle_velocity"][:, 1]))

    f0, p0 = net_force_and_momentum(a)
    impulse, p_start = 0.0, p0
    for _ in range(60):
        solver.step(a, b, run.dt)
        a, b = b, a
        f1, p1 = net_force_and_momentum(a)
        impulse += 0.5 * run.dt * (f0 + f1)
        f0 = f1
    assert abs(impulse) > 0.0 and p1 - p_start == pytest.approx(impulse, rel=1e-4)
