"""Pieces of a run of the crack patches, whose failed particles may stay part of the rock (docs/experiments/README.md).

The run's own `fragments` counts intact particles only; under crack_projection.patch and
multi_crack.patch a cracked particle that has not been released still carries load and links
its neighbours. This script reads RUN_DIR/checkpoint.npz and prints the failed, released and
cracked-only fractions, how many cracked particles hold two and three cracks (multi_crack),
and the pieces: connected components of the breakable particles not released, linked by pairs
that are not cut, of at least 1% of the particles (the fragments' minimum of gpdwarp/parts/fragments.py).

    .venv/bin/python docs/experiments/cracked_pieces.py RUN_DIR [RUN_DIR ...]
"""

import json
import sys

import numpy as np
import warp as wp
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

wp.config.quiet = True

from gpdwarp.scenarios.ucs import UCS  # noqa: E402

NOT_RELEASED = 1.0e29  # the patches date a cracked, unreleased particle's failure at 1e30

for run in sys.argv[1:]:
    summary = json.load(open(f"{run}/summary.json"))
    params = json.load(open(f"{run}/config.json"))["params"]
    data = np.load(f"{run}/checkpoint.npz")
    model, _ = UCS({"dx": params["dx"]}).build("cpu")
    offsets = model.neighbour_offsets.numpy()
    neighbours = model.neighbour_indices.numpy()[: offsets[-1]]
    n = model.particle_count
    damage, when = data["state.particle_damage"], data["state.particle_damage_time"]
    released = (damage != 0) & (when < NOT_RELEASED)
    cracked = (damage != 0) & ~released
    rock = ~released & model.particle_breakable_host
    owner = np.repeat(np.arange(n), np.diff(offsets))
    keep = (data["solver.pair_broken"][: offsets[-1]] == 0) & rock[owner] & rock[neighbours]
    graph = coo_matrix((np.ones(int(keep.sum())), (owner[keep], neighbours[keep])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    sizes = np.bincount(label[rock], minlength=count)
    pieces = np.sort(sizes[sizes >= 0.01 * n])[::-1]
    extra = ""
    if "solver.particle_crack_normal2" in data:
        two = np.linalg.norm(data["solver.particle_crack_normal2"], axis=1) > 0.5
        extra = f", two cracks {np.mean(two & cracked):.1%}, three {np.mean((data['solver.particle_crack3'] != 0) & cracked):.1%}"
    print(f"{run}: speed {params['speed']:g} m/s, peak {summary['peak_stress'] / 1e6:.1f} MPa, failed {np.mean(damage != 0):.1%}, "
          f"released {released.mean():.1%}, cracked only {cracked.mean():.1%}{extra}; pieces {len(pieces)} "
          f"({', '.join(f'{s / n:.1%}' for s in pieces)}); energy balance {summary['energy_balance_error_min']:+.3f} .. "
          f"{summary['energy_balance_error_max']:+.3f}")
