"""The phase-field law (`damage_law = phasefield`): a regularised damage field of length l = dx.

Each particle carries a damage d in [0, 1] that follows the AT2 phase-field equation with a
mixed-mode driving force from its Hoek-Brown onset on; the strain energy is split
volumetric-deviatoric (Amor et al. 2009), a damaged particle keeping its volumetric compression
(kernels/phasefield.py). No particle leaves the sums; the correction matrices stay the intact ones.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import DamageLaw, register_law
from gpdwarp.kernels import phasefield as phase_kernels

# the regularisation length in dx: the smallest the kernel's support (h = 1.2 dx) resolves, so
# that the crack band narrows with dx
PHASE_FIELD_LENGTH_RATIO = 1.0


@register_law
class PhaseFieldLaw(DamageLaw):
    name = "phasefield"
    description = "a regularised damage field (AT2, l = dx) driven from the Hoek-Brown onset, Amor split"
    damage_title = "phase-field damage"
    damage_continuous = True

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        n, d = model.particle_count, model.device
        self.phase_length = PHASE_FIELD_LENGTH_RATIO * model.dx
        # damage after this step's sweeps, the last step's, a sweep buffer, the driving force H
        # and the onset ratio Y_0
        self.phase_damage = wp.zeros(n, dtype=float, device=d)
        self.phase_damage_previous = wp.zeros(n, dtype=float, device=d)
        self.phase_damage_scratch = wp.zeros(n, dtype=float, device=d)
        self.phase_driving = wp.zeros(n, dtype=float, device=d)
        self.phase_onset = wp.zeros(n, dtype=float, device=d)

    def step(self, solver, state_in, state_out, time, dt):
        solver.ensure_correction()
        phase_kernels.launch_phase_field(solver.model, solver, self)
        phase_kernels.launch_stress_phase_field(solver.model, solver, self, state_in, state_out, time)

    def stress(self, solver, before, state):
        solver.ensure_correction()
        wp.copy(self.phase_damage_previous, self.phase_damage)
        phase_kernels.launch_stress_phase_field(solver.model, solver, self, before, state, state.time)

    def output_arrays(self):
        return {"phase_damage": self.phase_damage.numpy()}

    @classmethod
    def damage_field(cls, model, host):
        return host["phase_damage"].astype(np.float32)
