"""Probes that scenes read off host copies of a state: rigid-body reactions and layer displacements."""

from __future__ import annotations

import numpy as np


def plane_reaction(model, host: dict, name: str) -> float:
    """Total normal force [N] that plane `name` exerts on the particles (>= 0, pushing)."""
    k = model.plane_index(name)
    return float(np.sum(host["plane_force"][:, k], dtype=np.float64))


def layer_mean_displacement(host: dict, mask: np.ndarray, axis: int) -> float:
    return float(np.mean(host["particle_displacement"][mask, axis], dtype=np.float64))
