"""The energy of a State, read off host copies (never on the step path): the terms of the
balance (energies), the contact energies the kernels do not book, and the run's EnergyLedger."""

from __future__ import annotations

import numpy as np


def energies(model, host: dict) -> dict:
    """Energy terms [J]: kinetic, strain, plane-contact (penalty springs), viscous and hourglass
    dissipation, external work."""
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
        "hourglass_dissipation": float(np.sum(host["particle_hourglass_work"], dtype=np.float64)),
        "external_work": float(np.sum(host["particle_external_work"], dtype=np.float64)),
    }


def reference_pairs(model) -> tuple[np.ndarray, np.ndarray]:
    """(owner, neighbour) index arrays of every reference pair (CSR expanded), host side."""
    off = model.neighbour_offsets.numpy()
    return np.repeat(np.arange(model.particle_count), np.diff(off)), model.neighbour_indices.numpy()[: off[-1]].copy()


def particle_contact_energy(model, host: dict, pairs: tuple | None = None, reference_bonded: bool = False) -> float:
    """Penalty energy [J] of particle-particle contact (kernels/contact.py), sum over pairs of k (d_c - r)^2 / 2.

    Pairs closer than the contact distance d_c, except unbroken ones (both intact and
    neighbours in the reference configuration; with reference_bonded, as under the fault law, every
    reference pair), which the continuum handles, unless one end has left the sums (interaction factor 0:
    a released particle; kernels/contact.py). Searched among
    the damaged particles and their reference neighbours (a k-d tree on the host): contact
    between intact free surfaces of two fragments far from any damage is left out.
    """
    from scipy.spatial import cKDTree

    damaged = host["particle_damage"] != 0
    if not damaged.any():
        return 0.0
    if damaged.mean() > 0.25:
        which = np.arange(model.particle_count)
    else:
        owner, idx = pairs if pairs is not None else reference_pairs(model)
        candidates = damaged.copy()
        candidates[idx[damaged[owner]]] = True
        which = np.flatnonzero(candidates)
    X = model.reference_positions_host[which].astype(np.float64)
    x = X + host["particle_displacement"][which].astype(np.float64)
    tree = cKDTree(x, balanced_tree=False, compact_nodes=False)  # cheaper to build, as fast to query here
    pairs = tree.query_pairs(model.contact_distance, output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    i, j = pairs[:, 0], pairs[:, 1]
    intact = ~damaged[which]
    bonded = np.sum((X[i] - X[j]) ** 2, axis=1) < model.support_radius**2
    if not reference_bonded:
        bonded &= intact[i] & intact[j]
    in_sums = host["particle_interaction"][which] > 0.0  # GPDSolver.output_arrays
    bonded &= in_sums[i] & in_sums[j]
    r = np.linalg.norm(x[i[~bonded]] - x[j[~bonded]], axis=1)
    return float(np.sum(0.5 * model.contact_stiffness * (model.contact_distance - r) ** 2))


def cylinder_contact_energy(model, host: dict) -> float:
    """Penalty energy [J] of rigid-cylinder contact, |f|^2 / (2 k) per particle and cylinder (exact if frictionless)."""
    count = getattr(model, "cylinder_count", 0)
    if not count or "cylinder_force" not in host:
        return 0.0
    f = host["cylinder_force"][:, :count].astype(np.float64)
    # each particle's stiffness against each cylinder: the penalty, weighed by its contact area and the cylinder's
    # cushion (Model.particle_contact_weight_host, cylinder_stiffness_scale_host: 1 without them)
    k = model.cylinder_stiffness * np.outer(model.particle_contact_weight_host,
                                            model.cylinder_stiffness_scale_host[:count])
    f2 = np.sum(f * f, axis=-1)
    pushed = f2 > 0.0
    return float(np.sum(f2[pushed] / (2.0 * k[pushed])))


# The particle-contact energy needs a neighbour search on the host (a few ms for 10^4 particles):
# it is refreshed every this many records and held in between. It is a small term (crack faces
# pressed together; ~1% of the work in a 40 m/s impact).
CONTACT_ENERGY_EVERY = 5


class EnergyLedger:
    """The energy balance of a run, read off host copies of the state at every record.

        kinetic + strain + contact + viscous, hourglass and damage dissipation (+ the law's own
        terms, DamageLaw.ledger_terms: friction work)
            = initial energy + external work + re-forming energy

    Damage dissipation is booked per particle on the step path (State.particle_damage_dissipation,
    kernels/stress.py): while a failed particle's interaction factor f falls, the strain energy
    psi V (1 - f) it no longer holds is dissipated, step by step. The re-forming energy is the
    jump of the neighbours' strain energy (f psi V, f held) when a failed particle leaves their
    correction matrices at fixed displacement (State.particle_reform_energy, also booked on the
    step path): a numerical source, reported as `reform_energy` so that it is seen, not hidden
    in the error.
    The hourglass forces, which have no stored energy, are booked by their work
    (`hourglass_dissipation`, State.particle_hourglass_work). What the balance error holds is
    time integration (it shrinks with dt) and the host-side particle-contact estimate.

    energy_balance_error = (tracked - initial - external work - re-forming energy)
    / max over the run so far of (initial + external work), positive when the scheme created
    energy. It is 0 while nothing has been put in. The maximum, not the present value: a split
    Hopkinson bar takes back what it put in as the specimen unloads into it, and the error of
    a nearly empty ledger would be divided by nearly nothing; under platens and pins the work
    only grows, and the two are the same.
    """

    def __init__(self, model, law=None):
        self.model = model
        # particle contact skips every reference pair under a law that keeps them bonded
        self.reference_bonded = bool(law is not None and law.reference_pairs_bonded)
        # the law's own energy terms (DamageLaw.ledger_terms: friction work, ...), tracked beside
        # the damage dissipation
        self._law_terms = law.ledger_terms if law is not None else None
        self.initial_energy: float | None = None
        self.supplied = 0.0  # initial energy + external work at the last measure [J]
        self.supplied_max = 0.0  # its largest value so far [J]
        self.records = 0
        self.pair_contact = 0.0
        self._pairs = None

    def measure(self, host: dict, time: float, energy: dict, particle_contact: bool = False) -> dict:
        """Damage dissipation, particle and cylinder contact energies and the balance error at `time`.

        energy: the terms of energies(); particle_contact: the solver's particle contact is on.
        """
        damage_dissipation = float(np.sum(host["particle_damage_dissipation"], dtype=np.float64))
        law_terms = self._law_terms(host) if self._law_terms is not None else {}
        if not particle_contact:
            self.pair_contact = 0.0
        elif self.records % CONTACT_ENERGY_EVERY == 0:
            if self._pairs is None:
                self._pairs = reference_pairs(self.model)
            self.pair_contact = particle_contact_energy(self.model, host, self._pairs, self.reference_bonded)
        self.records += 1
        pair_contact = self.pair_contact
        cylinder_contact = cylinder_contact_energy(self.model, host)
        tracked = (energy["kinetic_energy"] + energy["strain_energy"] + energy["contact_energy"]
                   + energy["viscous_dissipation"] + energy["hourglass_dissipation"]
                   + damage_dissipation + pair_contact + cylinder_contact + sum(law_terms.values()))
        reform = float(np.sum(host["particle_reform_energy"], dtype=np.float64))
        if self.initial_energy is None:
            self.initial_energy = tracked - energy["external_work"] - reform
        supplied = self.supplied = self.initial_energy + energy["external_work"]
        self.supplied_max = max(self.supplied_max, supplied)
        excess = tracked - supplied - reform
        return {
            "reform_energy": reform,
            "damage_dissipation": damage_dissipation,
            **law_terms,
            "particle_contact_energy": pair_contact,
            "cylinder_contact_energy": cylinder_contact,
            "energy_excess": excess,
            "energy_balance_error": excess / self.supplied_max if self.supplied_max > 0.0 else 0.0,
        }

    def state_dict(self) -> tuple[dict, dict]:
        """(JSON scalars, arrays) for a checkpoint; every per-particle term lives in the State."""
        scalars = {"initial_energy": self.initial_energy, "records": self.records, "pair_contact": self.pair_contact,
                   "supplied_max": self.supplied_max}
        return scalars, {}

    def load_state_dict(self, scalars: dict, arrays: dict) -> None:
        self.initial_energy = scalars["initial_energy"]
        self.records = int(scalars["records"])
        self.pair_contact = float(scalars["pair_contact"])
        self.supplied_max = float(scalars.get("supplied_max", 0.0))
