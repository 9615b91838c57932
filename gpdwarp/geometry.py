"""Specimen shapes as particle lattices: cell-centred cubic lattices of spacing dx, cut by shape masks."""

from __future__ import annotations

import numpy as np


def lattice_counts(size, dx: float) -> np.ndarray:
    """Particles along each axis of a box of `size` [m]: round(size / dx), at least 1."""
    counts = np.rint(np.asarray(size, float) / dx).astype(int)
    return np.maximum(counts, 1)


def cuboid(size, dx: float, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Cell-centred lattice filling the box [origin, origin + size] [m]; shape [n, 3].

    The box is divided into round(size/dx) cells per axis, each holding one particle at
    its centre, so the particles' cells tile the box exactly (size is taken as counts * dx).
    """
    counts = lattice_counts(size, dx)
    axes = [origin[a] + (np.arange(counts[a]) + 0.5) * dx for a in range(3)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def face_layer(positions: np.ndarray, axis: int, side: str, dx: float) -> np.ndarray:
    """Boolean mask of the outermost particle layer on the `side` ('min' or 'max') of `axis`."""
    coord = positions[:, axis]
    edge = coord.min() if side == "min" else coord.max()
    return np.abs(coord - edge) < 0.25 * dx
