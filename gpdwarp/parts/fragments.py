"""Fragments: connected components of particles linked by unbroken neighbour pairs.

Under a law with a bond graph (BondFragmentCounter: the fault law, the phase field) every particle
belongs to the rock and a pair is broken once the law says so (DamageLaw.pair_state, q = 1): the fragments
are the components of the bond graph (scipy.sparse.csgraph), counted from a stated minimum size.

Under the particle law (FragmentCounter) a pair is unbroken while both its particles are intact
and no released particle cuts it (kernels/correction.py): exactly the pairs that still interact
in the solver. Components
smaller than `min_fraction` of the specimen's particles are debris, not fragments
(default 1%: at dx = 2 mm, 75 particles, 0.6 cm^3). Particles that cannot fail (the
platen contact layers of the ucs scene) belong to no fragment: on their own they would
count as two "fragments" of a specimen that is damaged through.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

DEFAULT_MIN_FRACTION = 0.01
# a law with a bond graph: a fragment has at least this many particles (at dx = 2 mm, 0.08 cm^3); the counts
# for other minimum sizes are reported beside it (BondFragmentCounter.COUNTED_SIZES)
DEFAULT_MIN_PARTICLES = 10


def _components(n: int, i: np.ndarray, j: np.ndarray, keep: np.ndarray) -> np.ndarray:
    graph = coo_matrix((np.ones(int(keep.sum()), np.int8), (i[keep], j[keep])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _each_pair_once(model):
    off = model.neighbour_offsets.numpy()
    idx = model.neighbour_indices.numpy()[: off[-1]]
    owner = np.repeat(np.arange(model.particle_count), np.diff(off))
    keep = owner < idx
    return owner[keep], idx[keep], np.flatnonzero(keep)


class BondFragmentCounter:
    """Fragments of a law with a bond graph: components over the pairs it has not broken (q < 1).

    A component counts as a fragment from `min_particles` particles on; smaller ones are debris.
    Returned with their masses [kg] (largest first), the largest one's share of the specimen's
    mass, and the counts for the minimum sizes of COUNTED_SIZES (particles) and of 1% and 5% of
    the mass, so that a reader sees how the count moves with the threshold."""

    COUNTED_SIZES = (1, 10, 100)

    def __init__(self, model, min_particles: int = DEFAULT_MIN_PARTICLES):
        self.pair_i, self.pair_j, self.pair_index = _each_pair_once(model)
        self.n = model.particle_count
        self.mass = model.particle_mass_host.astype(np.float64)
        self.total_mass = float(self.mass.sum())
        self.volume = float(model.dx**3)
        self.min_size = max(1, int(min_particles))
        self.min_fraction = self.min_size / self.n  # for the summary key it shares with FragmentCounter

    def __call__(self, pair_softening: np.ndarray) -> dict:
        """labels (fragment index by decreasing mass, -1 for debris), count, volumes [m^3], masses [kg]."""
        keep = pair_softening[self.pair_index] < 1.0
        comp = _components(self.n, self.pair_i, self.pair_j, keep)
        sizes = np.bincount(comp)
        masses = np.bincount(comp, weights=self.mass)
        big = np.flatnonzero(sizes >= self.min_size)
        order = big[np.argsort(-masses[big], kind="stable")]
        relabel = np.full(len(sizes), -1, dtype=np.int32)
        relabel[order] = np.arange(len(order), dtype=np.int32)
        share = masses / self.total_mass
        counts = {f"{k}_particles": int(np.count_nonzero(sizes >= k)) for k in self.COUNTED_SIZES}
        counts.update({"1pct_mass": int(np.count_nonzero(share >= 0.01)),
                       "5pct_mass": int(np.count_nonzero(share >= 0.05))})
        return {
            "labels": relabel[comp],
            "count": int(len(order)),
            "volumes": (sizes[order] * self.volume).tolist(),
            "masses": masses[order].tolist(),
            "largest_share": float(share.max()) if len(share) else 0.0,
            "counts_by_min_size": counts,
        }


class FragmentCounter:
    """Fragments of the particle law (intact breakable particles over uncut pairs)."""

    def __init__(self, model, min_fraction: float = DEFAULT_MIN_FRACTION):
        self.pair_i, self.pair_j, self.pair_index = _each_pair_once(model)
        self.mass = model.particle_mass_host.astype(np.float64)
        self.breakable = model.particle_breakable_host
        self.n = model.particle_count
        self.volume = float(model.dx**3)
        self.min_size = max(1, int(np.ceil(min_fraction * self.n)))
        self.min_fraction = min_fraction

    def __call__(self, damage: np.ndarray, pair_broken: np.ndarray | None = None) -> dict:
        """labels (fragment index by decreasing size, -1 for damaged or debris), count, volumes [m^3]."""
        intact = (damage == 0) & self.breakable
        keep = intact[self.pair_i] & intact[self.pair_j]
        if pair_broken is not None:
            keep &= pair_broken[self.pair_index] == 0
        comp = np.where(intact, _components(self.n, self.pair_i, self.pair_j, keep), -1)
        ids, sizes = np.unique(comp[intact], return_counts=True)
        big = sizes >= self.min_size
        order = np.argsort(-sizes[big], kind="stable")
        relabel = np.full(self.n + 1, -1, dtype=np.int32)
        relabel[ids[big][order]] = np.arange(int(big.sum()), dtype=np.int32)
        labels = relabel[comp]  # comp = -1 picks relabel[-1] = -1
        volumes = (sizes[big][order] * self.volume).tolist()
        masses = (sizes[big][order] * self.mass[0]).tolist() if self.n else []
        share = float(sizes.max() * self.mass[0] / self.mass.sum()) if sizes.size else 0.0
        return {"labels": labels, "count": int(big.sum()), "volumes": volumes, "masses": masses, "largest_share": share}


# The paper's reading of its pictures: a piece is a connected region of rock that looks intact, its
# particles' damage below PAPER_CRACK_DAMAGE, linked through lattice neighbours (reference distance at
# most LATTICE_NEIGHBOUR dx: the 6 nearest of the cubic lattice), counted from 1% and 5% of the mass
PAPER_CRACK_DAMAGE = 0.5
LATTICE_NEIGHBOUR = 1.05
PIECE_MASS_SHARES = (0.01, 0.05)


def _piece_counts(comp: np.ndarray, member: np.ndarray, mass: np.ndarray, total_mass: float) -> dict:
    """Counts of the components (labels `comp` of the `member` particles) of at least each share in
    PIECE_MASS_SHARES of `total_mass`, and the shares of those of at least the smallest, largest first."""
    masses = np.bincount(comp[member], weights=mass[member])
    shares = np.sort(masses / total_mass)[::-1]
    out = {f"{round(100 * f)}pct": int(np.count_nonzero(shares >= f)) for f in PIECE_MASS_SHARES}
    out["shares"] = [float(x) for x in shares[shares >= min(PIECE_MASS_SHARES)]]
    return out


class PaperPieceCounter:
    """Pieces as the paper reads its pictures: connected regions of breakable particles with damage <
    PAPER_CRACK_DAMAGE over lattice neighbours, and the share of the particles at damage >= it.
    Particles that cannot fail (the platen layers of ucs, the rock at the pins of nscb) are the
    loading's, not the specimen's, and belong to no piece (as in FragmentCounter)."""

    def __init__(self, model):
        i, j, _ = _each_pair_once(model)
        X = model.reference_positions_host.astype(np.float64)
        near = np.sum((X[i] - X[j]) ** 2, axis=1) <= (LATTICE_NEIGHBOUR * model.dx) ** 2
        self.pair_i, self.pair_j = i[near], j[near]
        self.n = model.particle_count
        self.mass = model.particle_mass_host.astype(np.float64)
        self.total_mass = float(self.mass.sum())
        self.breakable = model.particle_breakable_host.astype(bool)

    def __call__(self, damage: np.ndarray) -> dict:
        rock = (damage < PAPER_CRACK_DAMAGE) & self.breakable
        comp = _components(self.n, self.pair_i, self.pair_j, rock[self.pair_i] & rock[self.pair_j])
        out = _piece_counts(comp, rock, self.mass, self.total_mass)
        out["cracked_share"] = float(np.mean(damage >= PAPER_CRACK_DAMAGE))
        return out


class SeparatedPieceCounter:
    """Pieces that have come apart: components of the breakable particles over the pairs the law has not
    broken (DamageLaw.pair_state: q < 1) with both ends breakable, from 1% and 5% of the mass."""

    def __init__(self, model):
        self.pair_i, self.pair_j, self.pair_index = _each_pair_once(model)
        self.n = model.particle_count
        self.mass = model.particle_mass_host.astype(np.float64)
        self.total_mass = float(self.mass.sum())
        self.breakable = model.particle_breakable_host.astype(bool)

    def __call__(self, pair_softening: np.ndarray) -> dict:
        keep = ((pair_softening[self.pair_index] < 1.0) & self.breakable[self.pair_i] & self.breakable[self.pair_j])
        comp = _components(self.n, self.pair_i, self.pair_j, keep)
        return _piece_counts(comp, self.breakable, self.mass, self.total_mass)

