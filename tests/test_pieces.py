"""Pieces counted two ways (gpdwarp/parts/fragments.py, gpdwarp/parts/fracture.py): as the paper reads its
pictures (regions of particles with damage < 0.5 over lattice neighbours) and as separated pieces (over
the pairs the law has not broken), at the loss of capacity and at the end. Exact counts on constructed
states: a block cut through by a one-layer crack is two pieces of known mass."""

from __future__ import annotations

import numpy as np
import pytest

from gpdwarp import Material, ModelBuilder
from gpdwarp.core.geometry import cuboid
from gpdwarp.core.laws import law_class, pair_ends
from gpdwarp.parts.fracture import FractureProbe
from gpdwarp.parts.fragments import PaperPieceCounter, SeparatedPieceCounter

DX = 2.0e-3


@pytest.fixture(scope="module")
def block():
    """A 40 x 20 x 8 mm block (20 x 10 x 4 particles), its end layers in x unbreakable."""
    builder = ModelBuilder(Material(), DX)
    builder.add_particles(cuboid((0.040, 0.020, 0.008), DX))
    X = np.concatenate(builder._positions)
    ends = (X[:, 0] < DX) | (X[:, 0] > 0.040 - DX)
    return builder.finalize("cpu", breakable=~ends), X


def test_a_cracked_layer_splits_the_paper_reading_in_two(block):
    """Damage 1 on the layer x = 21 mm (the 11th of 20): regions of 9 and 8 breakable layers beside it, 45% and
    40% of the mass (the two end layers, 10%, belong to no piece); 5% of the particles cracked."""
    model, X = block
    d = np.where(np.abs(X[:, 0] - 0.021) < 0.5 * DX, 1.0, 0.0)
    out = PaperPieceCounter(model)(d)
    assert out["5pct"] == 2 and out["1pct"] == 2
    np.testing.assert_allclose(out["shares"], [0.45, 0.40], rtol=1e-12)
    assert out["cracked_share"] == pytest.approx(0.05, rel=1e-12)
    # damage 0.4 on that layer is not a crack to the eye (below 0.5): one piece of 90%
    out = PaperPieceCounter(model)(0.4 * d)
    assert out["5pct"] == 1 and out["shares"] == [pytest.approx(0.9)]  # 18 breakable layers of 20


def test_pairs_broken_across_a_plane_separate_two_pieces(block):
    """Every pair crossing x = 20 mm broken: two separated pieces of 9 breakable layers and the crack's
    neighbours, 45% + 5% = 50% of the particles minus the end layer each: 45% each."""
    model, X = block
    owner, neighbour = pair_ends(model)
    q = np.where((X[owner, 0] - 0.020) * (X[neighbour, 0] - 0.020) < 0.0, 1.0, 0.0)
    out = SeparatedPieceCounter(model)(q)
    assert out["5pct"] == 2
    np.testing.assert_allclose(out["shares"], [0.45, 0.45], rtol=1e-12)


def test_the_probe_counts_at_the_loss_of_capacity_and_at_the_end(block):
    """The probe keeps the pieces of the first record past the peak with the load below 30% of it while the
    rock is failing, not those of an earlier dip with nothing failed, and reports both moments."""
    model, X = block
    probe = FractureProbe(model, 1.0, damage_law="particle", loss_ratio=0.3)
    n = model.particle_count
    intact = {"particle_damage": np.zeros(n, np.int32), "pair_broken": np.zeros(model.pair_count, np.uint8)}
    crack = (np.abs(X[:, 0] - 0.021) < 0.5 * DX).astype(np.int32)
    # the released layer cuts the pairs that reach across it (as kernels/correction.py's Gabriel test does)
    owner, neighbour = pair_ends(model)
    across = ((X[owner, 0] - 0.021) * (X[neighbour, 0] - 0.021) < 0.0).astype(np.uint8)
    cracked = {"particle_damage": crack, "pair_broken": across}
    for t, load, host in ((0.0, 10.0, intact), (1.0, 2.0, intact), (2.0, 100.0, intact), (3.0, 50.0, cracked),
                          (4.0, 20.0, cracked), (5.0, 10.0, cracked)):
        probe.measure(host, t, load=load)
    s = probe.pieces_summary(cracked)
    assert s["capacity_loss_time"] == 4.0 and s["capacity_loss_load"] == 20.0
    assert s["pieces_paper_5pct_at_loss"] == 2 and s["pieces_paper_5pct_at_end"] == 2
    assert s["cracked_share_at_loss"] == pytest.approx(0.05)
    # the particle law's separated pieces: a failed particle's pairs are broken (its pair_state)
    assert s["pieces_separated_5pct_at_end"] == 2


def test_every_law_states_its_pairs_and_damage_field():
    """Each registered law gives a damage field in [0, 1] and a pair state for the counts (the defaults or
    its own), on a state with nothing failed: no piece is cut."""
    builder = ModelBuilder(Material(), DX)
    builder.add_particles(cuboid((0.012, 0.012, 0.012), DX))
    model = builder.finalize("cpu")
    from gpdwarp import GPDSolver

    for name in ("particle", "phasefield", "fault", "none"):
        solver = GPDSolver(model, damage=True, damage_law=name)
        state = model.state()
        solver.update_forces(state)
        host = {**state.numpy(), **solver.output_arrays()}
        law = law_class(name)
        d = law.damage_field(model, host)
        q, _ = law.pair_state(model, host)
        assert d.shape == (model.particle_count,) and np.all(d == 0.0), name
        assert q.shape == (model.pair_count,) and np.all(q < 1.0), name
