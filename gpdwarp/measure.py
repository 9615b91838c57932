"""Quantities read off a state on the host, for recorders (never on the step path)."""

from __future__ import annotations

import numpy as np


def energies(model, host: dict) -> dict:
    """Energy terms [J]: kinetic, strain, plane-contact (penalty springs), viscous dissipation, external work."""
    m = model.particle_mass_host
    v = host["particle_velocity"]
    kinetic = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
    strain = float(np.sum(host["particle_strain_energy"], dtype=np.float64))
    fn = host["plane_force"][:, : model.plane_count]
    contact = float(np.sum(0.5 * fn.astype(np.float64) ** 2 / model.plane_stiffness))
    return {
        "kinetic_energy": kinetic,
        "strain_energy": strain,
        "contact_energy": contact,
        "viscous_dissipation": float(np.sum(host["particle_viscous_dissipation"], dtype=np.float64)),
        "external_work": float(np.sum(host["particle_external_work"], dtype=np.float64)),
    }


def plane_reaction(model, host: dict, name: str) -> float:
    """Total normal force [N] that plane `name` exerts on the particles (>= 0, pushing)."""
    k = model.plane_index(name)
    return float(np.sum(host["plane_force"][:, k], dtype=np.float64))


def layer_mean_displacement(host: dict, mask: np.ndarray, axis: int) -> float:
    return float(np.mean(host["particle_displacement"][mask, axis], dtype=np.float64))
