"""The particle law (`damage_law = particle`, the default): the paper's section 2.2 read literally.

A particle that meets its 3D Hoek-Brown criterion is released: its interaction factor f falls
from 1 to 0 over `release_time` (default dx / c_R; 0 for the instantaneous release), its stress
is scaled by f, and once f = 0 it is traction free and out of every sum; the pairs a released
particle lies across are cut for good and its neighbours' correction matrices re-formed without
it (kernels/correction.py), the strain energy that adds booked as re-forming energy. Kernels:
kernels/damage.py. Fragments are the components of the intact particles over the uncut pairs.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import DamageLaw, register_law
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import damage as damage_kernels


@register_law
class ParticleLaw(DamageLaw):
    name = "particle"
    description = "a failed particle is released: traction free, out of every sum (the paper's s.2.2 read literally)"
    options = {"release_time": None}
    releases_particles = True
    reference_pairs_bonded = False
    bond_graph = False
    damage_title = "failed"

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        if self.release_time is None:
            self.release_time = model.dx / model.material.rayleigh_wave_speed
        self.release_time = float(self.release_time)
        # f V psi of the particles about to be re-formed, before it (kernels/damage.py); -1: none
        self.particle_energy_before_reform = wp.full(model.particle_count, -1.0, dtype=float, device=model.device)

    def step(self, solver, state_in, state_out, time, dt):
        m = solver.model
        # strain energy of the particles whose correction this step re-forms, before it
        damage_kernels.launch_energy_before_reform(m, solver, self, state_in, state_out, time)
        damage_kernels.launch_interaction_factor(m, solver, self, state_in, time)
        correction_kernels.launch_correction(m, solver)
        damage_kernels.launch_stress(m, solver, self, state_in, state_out, time, dt)

    def stress(self, solver, before, state):
        m = solver.model
        # forces at a given state re-form to what the state implies: nothing to book
        self.particle_energy_before_reform.fill_(-1.0)
        damage_kernels.launch_interaction_factor(m, solver, self, state, state.time)
        correction_kernels.launch_correction(m, solver)
        damage_kernels.launch_stress(m, solver, self, before, state, state.time, 0.0)

    @classmethod
    def pair_state(cls, model, host):
        """A pair is broken once either end has failed (it is released) or a released particle cuts it."""
        q, mode = super().pair_state(model, host)
        cut = host.get("pair_broken")
        if cut is not None:
            q = np.where(cut[: model.pair_count] != 0, 1.0, q)
        return q, mode
