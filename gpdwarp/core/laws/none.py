"""No damage (`damage_law = none`): elastic rock, no criterion check, nothing fails.

A scene's geometry, loading and outputs with rock that never breaks: to check a specimen's
elastic response and its loading before a fracture run (`gpdwarp run ucs --set damage_law=none`
gives ucs-elastic's modulus), and the solver of every elastic scene and test (GPDSolver with
damage=False). Kernel: kernels/stress.py compute_elastic_stress.
"""

from __future__ import annotations

from gpdwarp.core.laws.base import DamageLaw, register_law
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import stress as stress_kernels


@register_law
class NoDamage(DamageLaw):
    name = "none"
    description = "elastic rock: no criterion check, nothing fails (check a scene's elastic response and loading)"
    checks_failure = False

    def step(self, solver, state_in, state_out, time, dt):
        # the correction matrices are formed at the first step (and after a state is loaded)
        correction_kernels.launch_correction(solver.model, solver)
        stress_kernels.launch_elastic_stress(solver.model, solver, state_out)

    def stress(self, solver, before, state):
        correction_kernels.launch_correction(solver.model, solver)
        stress_kernels.launch_elastic_stress(solver.model, solver, state)
