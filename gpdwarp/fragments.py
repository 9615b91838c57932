"""Fragments: connected components of intact particles linked by unbroken neighbour pairs.

A pair is unbroken while both its particles are intact and no released particle cuts it
(kernels/correction.py): exactly the pairs that still interact in the solver. Components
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


class FragmentCounter:
    def __init__(self, model, min_fraction: float = DEFAULT_MIN_FRACTION):
        off = model.neighbour_offsets.numpy()
        idx = model.neighbour_indices.numpy()[: off[-1]]
        owner = np.repeat(np.arange(model.particle_count), np.diff(off))
        keep = owner < idx  # each pair once
        self.pair_i, self.pair_j = owner[keep], idx[keep]
        self.pair_index = np.flatnonzero(keep)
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
        graph = coo_matrix((np.ones(int(keep.sum()), np.int8), (self.pair_i[keep], self.pair_j[keep])), shape=(self.n, self.n))
        _, comp = connected_components(graph, directed=False)
        comp = np.where(intact, comp, -1)
        ids, sizes = np.unique(comp[intact], return_counts=True)
        big = sizes >= self.min_size
        order = np.argsort(-sizes[big], kind="stable")
        relabel = np.full(self.n + 1, -1, dtype=np.int32)
        relabel[ids[big][order]] = np.arange(int(big.sum()), dtype=np.int32)
        labels = relabel[comp]  # comp = -1 picks relabel[-1] = -1
        volumes = (sizes[big][order] * self.volume).tolist()
        return {"labels": labels, "count": int(big.sum()), "volumes": volumes}
