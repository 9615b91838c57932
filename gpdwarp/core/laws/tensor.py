"""The tensor law (`damage_law = tensor`): a damage tensor grows along the tensile principal strains.

After Spheral's TensorDamageModel (Benz and Asphaug 1994): from its Hoek-Brown onset a particle's
damage tensor D grows along its tensile principal strains at c_g / R_s; the stress is that of an
energy minimised over mode I crack openings along D's eigenvectors, compression kept
(kernels/tensor.py). A pair is broken where either end's damage along it, n . D . n, reaches
CRACK_DAMAGE.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import CRACK_DAMAGE, DamageLaw, pair_ends, register_law
from gpdwarp.kernels import tensor as tensor_kernels


def pair_directions(model) -> np.ndarray:
    """Unit reference direction of every listed pair, owner to neighbour, float32, cached on the model."""
    cached = getattr(model, "_pair_directions_host", None)
    if cached is None:
        owner, neighbour = pair_ends(model)
        X = model.reference_positions_host.astype(np.float64)
        e = X[neighbour] - X[owner]
        cached = (e / np.linalg.norm(e, axis=1)[:, None]).astype(np.float32)
        model._pair_directions_host = cached
    return cached


@register_law
class TensorLaw(DamageLaw):
    name = "tensor"
    description = "a damage tensor grows along the tensile principal strains (Benz-Asphaug), compression kept"
    damage_title = "largest damage eigenvalue"
    damage_continuous = True

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        n, d = model.particle_count, model.device
        # each particle's damage tensor D (reference frame, zero while intact), its strain at the last
        # step (for the energy the growth takes out of the step), and the growth rate c_g / R_s of
        # d^(1/3) [1/s]
        self.tensor_growth_rate = (tensor_kernels.CRACK_GROWTH_MULTIPLIER * model.material.p_wave_speed
                                   / model.support_radius)
        self.tensor_damage = wp.zeros(n, dtype=wp.mat33, device=d)
        self.tensor_last_strain = wp.zeros(n, dtype=wp.mat33, device=d)

    def step(self, solver, state_in, state_out, time, dt):
        solver.ensure_correction()
        tensor_kernels.launch_stress_tensor(solver.model, solver, self, state_in, state_out, time, dt)

    def stress(self, solver, before, state):
        # the degraded stress at the state's strain with the damage held (no growth)
        solver.ensure_correction()
        tensor_kernels.launch_stress_tensor(solver.model, solver, self, before, state, state.time, 0.0, stepping=False)

    def output_arrays(self):
        return {"tensor_damage": self.tensor_damage.numpy()}

    def open_pore(self, solver, state, particle):
        """Fully damaged along every direction: a no-tension inclusion that keeps its compression."""
        super().open_pore(solver, state, particle)
        D = self.tensor_damage.numpy()
        D[particle] = np.eye(3, dtype=D.dtype)
        self.tensor_damage.assign(D)

    @classmethod
    def damage_field(cls, model, host):
        """The largest eigenvalue of the damage tensor."""
        return np.linalg.eigvalsh(host["tensor_damage"].astype(np.float64))[:, -1].astype(np.float32)

    @classmethod
    def pair_state(cls, model, host):
        """A pair is broken when either end's damage along the pair's reference direction n, n . D . n,
        is >= CRACK_DAMAGE; the mode is that of the more damaged end."""
        owner, neighbour = pair_ends(model)
        D, n, damage = host["tensor_damage"], pair_directions(model), host["particle_damage"]
        a = np.einsum("pi,pij,pj->p", n, D[owner], n)
        b = np.einsum("pi,pij,pj->p", n, D[neighbour], n)
        ends = np.maximum(a, b)
        q = np.where(ends >= CRACK_DAMAGE, 1.0, np.clip(ends, 0.0, 1.0))
        return q, np.where(a >= b, damage[owner], damage[neighbour])
