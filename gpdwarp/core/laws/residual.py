"""The residual law (`damage_law = residual`): a failed particle keeps a frictional strength without cohesion.

From its failure on a particle is cohesionless Drucker-Prager rock (Byerlee's mu_r = 0.6, a
tension cut-off), a radial return on a per-particle plastic strain (kernels/residual.py). No
particle leaves the sums; the correction matrices stay the intact ones. Fragments are the
components of the intact particles over pairs of intact particles.
"""

from __future__ import annotations

import warp as wp

from gpdwarp.core.laws.base import DamageLaw, register_law
from gpdwarp.kernels import residual as residual_kernels


@register_law
class ResidualLaw(DamageLaw):
    name = "residual"
    description = "a failed particle becomes cohesionless frictional rock (Drucker-Prager, mu_r = 0.6)"

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        n, d = model.particle_count, model.device
        # each particle's plastic strain E_p (zero while intact), its strain at the last step (for the
        # energy the return takes out of the step), and the slope q / p of the frictional cone
        self.residual_cone_slope = residual_kernels.cone_slope()
        self.residual_plastic_strain = wp.zeros(n, dtype=wp.mat33, device=d)
        self.residual_last_strain = wp.zeros(n, dtype=wp.mat33, device=d)

    def step(self, solver, state_in, state_out, time, dt):
        solver.ensure_correction()
        residual_kernels.launch_stress_residual(solver.model, solver, self, state_in, state_out, time)

    def stress(self, solver, before, state):
        # the return at the state's strain from the plastic strain held: on the cone already unless
        # the displacement was changed by hand
        solver.ensure_correction()
        residual_kernels.launch_stress_residual(solver.model, solver, self, before, state, state.time, stepping=False)

    def output_arrays(self):
        return {"residual_plastic_strain": self.residual_plastic_strain.numpy()}
