"""Invariance under placement: a scene moved by metres or turned onto another loading axis gives
the answer it gives at its origin (gpdwarp/core/geometry.py Placement, gpdwarp/core/model.py origin).

The model keeps the user's coordinates in float64 and gives its kernels float32 offsets from
its origin, the placement's origin. A moved scene therefore computes on the same float32
numbers as at its origin: everything the kernels produce is bit-identical, and what differs is
host-side float64 arithmetic on the user's coordinates (gauge lengths, ~1e-15 relative). A turned
scene has the same numbers in permuted components, so sums over x, y, z run in another order:
float32 rounding (~1e-7 per operation) accumulated over a run, measured 1.1e-5 on E and 1e-4 on
the peak (a failure cascade amplifies rounding). The tolerances below are set from those.
"""

from __future__ import annotations

import numpy as np
import pytest

import gpdwarp.scenarios.ucs_elastic as ucs_elastic_module
from gpdwarp.core.geometry import Placement, Slit
from gpdwarp.run.runner import Run
from gpdwarp.scenarios.nscb import NSCB
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.scenarios.ucs_elastic import UCSElastic

MOVED = ({"origin_x": 5.0, "origin_y": -3.0, "origin_z": 7.0}, {"origin_x": -6.5, "origin_y": -4.0, "origin_z": -5.0})
TURNED = ({"load_axis": "x"}, {"load_axis": "z", "origin_x": 3.0})
# host-side float64 on coordinates of ~10 m: 1e-15 relative, amplified by the least-squares fit
MOVED_RTOL = 1e-9
# float32 rounding in another summation order, measured 1.1e-5 (E, nu) and 1.0e-4 (peak, after
# the first failures): a factor 10 and 5 above
TURNED_RTOL_ELASTIC = 1e-4
TURNED_RTOL_PEAK = 5e-4
# a failure cascade may reorder two nearly simultaneous failures under rounding: a floor of 2% of
# the damaged particles on the differences the tests allow (measured 0 under the particle law)
PATTERN_TOLERANCE = 0.02


def test_placement_maps_points_vectors_and_boxes_and_back():
    p = Placement.onto("y", "x", origin=(5.0, -3.0, 7.0))
    assert p.axis(1) == 0 and p.axis(0) == 2 and p.axis(2) == 1
    assert np.allclose(p.rotation @ [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    assert np.isclose(np.linalg.det(p.rotation), 1.0)  # a proper rotation, not a mirror
    X = np.random.default_rng(0).normal(size=(50, 3))
    assert np.allclose(p.points(X), np.asarray(p.origin) + X @ p.rotation.T, rtol=0, atol=1e-15)
    assert np.allclose(p.native_points(p.points(X)), X, rtol=0, atol=1e-14)
    slit = Slit((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), hi=(np.inf, 0.005, np.inf))
    placed = slit.placed(p)
    Xi, Xj = np.array([[-1e-3, 2e-3, 0.0], [-1e-3, 6e-3, 0.0]]), np.array([[1e-3, 2e-3, 0.0], [1e-3, 6e-3, 0.0]])
    assert np.array_equal(slit.severs(Xi, Xj), [True, False])
    assert np.array_equal(placed.severs(p.points(Xi), p.points(Xj)), slit.severs(Xi, Xj))


def _run(scene):
    run = Run(scene, None, quiet=True)
    return run, run.execute()


@pytest.fixture(scope="module")
def elastic_runs():
    # dx 4 mm: 900 particles, a second a run
    return {name: _run(UCSElastic({"dx": 0.004, **p}))[1] for name, p in
            [("origin", {})] + [(f"moved{k}", p) for k, p in enumerate(MOVED)] +
            [(f"turned{k}", p) for k, p in enumerate(TURNED)]}


def test_moved_and_turned_elastic_prism_gives_the_same_e_and_nu(elastic_runs):
    ref = elastic_runs["origin"]
    for name, out in elastic_runs.items():
        rtol = MOVED_RTOL if name.startswith("moved") else TURNED_RTOL_ELASTIC
        for key in ("youngs_modulus_measured", "poisson_ratio_measured"):
            assert out[key] == pytest.approx(ref[key], rel=rtol), (name, key)


def test_absolute_float32_coordinates_were_the_cause(elastic_runs, monkeypatch):
    """The test above can fail: with the kernels on absolute float32 coordinates (model origin
    forced to 0), the prism 3 m from the origin loses 2.2% of its E (measured; the rounding of
    coordinates of 3 m, 2.4e-7 m, is the platen penetration at this strain) against < 1e-9 with offsets."""
    original = ucs_elastic_module.prism_between_platens

    def absolute(*args, **kwargs):
        builder, positions, probe = original(*args, **kwargs)
        builder.origin = (0.0, 0.0, 0.0)
        return builder, positions, probe

    placed = {"dx": 0.004, "origin_x": 3.0, "origin_y": 3.0, "origin_z": 3.0}
    good = _run(UCSElastic(placed))[1]["youngs_modulus_measured"]
    monkeypatch.setattr(ucs_elastic_module, "prism_between_platens", absolute)
    bad = _run(UCSElastic(placed))[1]["youngs_modulus_measured"]
    ref = elastic_runs["origin"]["youngs_modulus_measured"]  # the same scene at the origin, run once
    assert good == pytest.approx(ref, rel=MOVED_RTOL)
    assert abs(bad / ref - 1.0) > 0.01


@pytest.mark.parametrize("law", ["particle", "fault"])
def test_moved_and_turned_fracture_gives_the_same_peak_and_damage_pattern(law):
    """ucs at dx 4 mm, 2 m/s, omega 20: peak stress and the set of damaged particles (the same
    particles with the same Weibull draws: the placement keeps their order).

    A moved scene is bit-identical. A turned one rounds differently, and a failure cascade
    amplifies rounding: the yardstick is the same scene with its platen speed changed by 2^-20
    (1e-6, the float32 rounding of a few operations), run beside it. Measured under the pair law (retired since):
    that perturbation changes 81 of 661 damaged particles, the turns 18 and 73; under the
    particle law 0 for all. The turned scene must differ by at most twice the perturbed one
    (plus 2% of the damaged particles)."""
    base = {"dx": 0.004, "damage_law": law}
    ref_run, ref = _run(UCS(base))
    ref_damage = ref_run.state.particle_damage.numpy() != 0
    assert ref_damage.sum() > 100  # the pattern is one worth comparing
    nudged_run, nudged = _run(UCS({**base, "speed": 2.0 * (1.0 + 2.0**-20)}))
    nudged_differ = np.count_nonzero((nudged_run.state.particle_damage.numpy() != 0) != ref_damage)
    allowed = 2 * nudged_differ + PATTERN_TOLERANCE * ref_damage.sum()
    for name, p in [(f"moved{k}", p) for k, p in enumerate(MOVED)] + [(f"turned{k}", p) for k, p in enumerate(TURNED)]:
        run, out = _run(UCS({**base, **p}))
        damage = run.state.particle_damage.numpy() != 0
        if name.startswith("moved"):
            assert out["peak_stress"] == ref["peak_stress"], name  # bit-identical kernels
            assert np.array_equal(damage, ref_damage), name
        else:
            assert out["peak_stress"] == pytest.approx(ref["peak_stress"], rel=TURNED_RTOL_PEAK), name
            assert np.count_nonzero(damage != ref_damage) <= allowed, (name, nudged_differ)
            assert abs(out["damaged_fraction"] - ref["damaged_fraction"]) <= allowed / len(damage), name


def test_moved_and_turned_nscb_gives_the_same_forces_and_damage():
    """NSCB at dx 2.5 mm over its first 40 us (the head force rises, peaks at 9.2 kN and falls as
    the disc fails): the head and support forces along the placed load axis and the damaged
    particles. Moved: the same to float64 rounding. Turned: against the yardstick of the same
    scene with its head speed changed by 2^-20 (measured: mean |force change| 1.9 N for that
    perturbation, 1.1 and 0.3 N for the turns onto z and x)."""
    base = {"dx": 0.0025, "time_cap": 40.0e-6, "loading": "platen", "damage_law": "particle"}

    def forces(run):
        return np.array([[r["head_force"], r["support_force"]] for r in run.history])

    ref_run, _ = _run(NSCB(base))
    ref_forces, ref_damage = forces(ref_run), ref_run.state.particle_damage.numpy() != 0
    assert ref_forces[:, 0].max() > 5.0e3 and ref_damage.sum() > 100
    nudged_run, _ = _run(NSCB({**base, "speed": 2.25 * (1.0 + 2.0**-20)}))
    nudged_change = np.abs(forces(nudged_run) - ref_forces).mean()
    nudged_differ = np.count_nonzero((nudged_run.state.particle_damage.numpy() != 0) != ref_damage)
    for p in (MOVED[0], {"load_axis": "z", "origin_x": -2.0}):
        run, _ = _run(NSCB({**base, **p}))
        f, damage = forces(run), run.state.particle_damage.numpy() != 0
        assert f.shape == ref_forces.shape, p
        if "load_axis" not in p:
            assert np.allclose(f, ref_forces, rtol=MOVED_RTOL, atol=MOVED_RTOL * ref_forces.max()), p
            assert np.array_equal(damage, ref_damage), p
        else:
            assert f[:, 0].max() == pytest.approx(ref_forces[:, 0].max(), rel=TURNED_RTOL_PEAK), p
            assert np.abs(f - ref_forces).mean() <= 2.0 * nudged_change + 1e-4 * ref_forces.max(), p
            assert np.count_nonzero(damage != ref_damage) <= 2 * nudged_differ + PATTERN_TOLERANCE * ref_damage.sum(), p


def test_moved_nscb_between_bars_gives_the_same_bar_signals():
    """NSCB between split Hopkinson bars (loading=shpb), dx 2.5 mm, the first 40 us: moved by
    metres, the bar ends (the head on the incident bar, the pins on the transmitted bar) compute
    on the same offsets, so the 1- and 2-wave forces and the gauge strains agree to float64 rounding
    of the history (MOVED_RTOL), as for the rigid head above. (Turned onto z with a 3 m offset,
    measured: the peak 1-wave force 1448.0 against 1448.9 N, the split and initiation times equal.)"""
    base = {"dx": 0.0025, "time_cap": 40.0e-6, "loading": "shpb"}
    keys = ("front_force", "back_force", "incident_gauge_strain", "transmitted_gauge_strain")

    def signals(run):
        return np.array([[r[k] for k in keys] for r in run.history])

    ref_run, _ = _run(NSCB(base))
    ref = signals(ref_run)
    assert ref[:, 1].max() > 500.0  # the pins carried load through the transmitted bar
    run, _ = _run(NSCB({**base, **MOVED[0]}))
    got = signals(run)
    assert got.shape == ref.shape
    for c in range(len(keys)):
        assert np.allclose(got[:, c], ref[:, c], rtol=MOVED_RTOL, atol=MOVED_RTOL * np.abs(ref[:, c]).max()), keys[c]
