"""GPDSolver: advances a State by one explicit step; it never writes files."""

from __future__ import annotations

import numpy as np
import warp as wp

from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels import integrate as integrate_kernels
from gpdwarp.kernels import stress as stress_kernels
from gpdwarp.model import Model
from gpdwarp.state import State

# dt = CFL_FACTOR * dx / c_p. Explicit SPH with h = 1.2 dx and the plane penalty of
# model.PLANE_PENALTY_FACTOR is stable up to about 0.5 (measured by tests/test_stability.py);
# 0.3 keeps a margin for fragments in contact and large rotations.
CFL_FACTOR = 0.3

# Ganzenmueller's hourglass coefficient (dimensionless, with our kernel normalisation); 0.1 is
# TrixiParticles' default for the same formula. It vanishes for affine fields.
HOURGLASS_ALPHA = 0.1
# Monaghan viscosity: linear term only. Its stress is about alpha rho c_p h strain-rate, 3 MPa
# at 667 /s and dx = 2 mm (under 2% of the peak stress there), yet it damps the ringing
# released when particles fail.
VISCOSITY_ALPHA = 0.2
VISCOSITY_BETA = 0.0


class GPDSolver:
    """Total-Lagrangian GPD with corrected kernel gradients and optional elastic-brittle damage.

    Args:
        model: the reference configuration.
        damage: evaluate the 3D Hoek-Brown criterion every step (elastic-brittle damage).
        hourglass_alpha, viscosity_alpha, viscosity_beta: numerical stabilisation (see constants).
    """

    def __init__(
        self,
        model: Model,
        damage: bool = False,
        hourglass_alpha: float = HOURGLASS_ALPHA,
        viscosity_alpha: float = VISCOSITY_ALPHA,
        viscosity_beta: float = VISCOSITY_BETA,
    ):
        self.model = model
        self.damage_enabled = bool(damage)
        self.hourglass_alpha = float(hourglass_alpha)
        self.viscosity_alpha = float(viscosity_alpha)
        self.viscosity_beta = float(viscosity_beta)
        n, d = model.particle_count, model.device
        self.particle_correction = wp.zeros(n, dtype=wp.mat33, device=d)
        self.particle_dirty = wp.ones(n, dtype=wp.int32, device=d)
        self.particle_pk1_corrected = wp.zeros(n, dtype=wp.mat33, device=d)
        self.particle_viscous_power = wp.zeros(n, dtype=float, device=d)

    def stable_time_step(self) -> float:
        """CFL-limited step [s] from the P-wave speed."""
        return CFL_FACTOR * self.model.dx / self.model.material.p_wave_speed

    def invalidate_correction(self) -> None:
        """Recompute every correction matrix before the next step (after loading a state)."""
        self.particle_dirty.fill_(1)

    def update_forces(self, state: State) -> None:
        """Stress and forces at the state's displacement, without advancing time."""
        m = self.model
        correction_kernels.launch_correction(m, state.particle_damage, self.particle_dirty, self.particle_correction)
        stress_kernels.launch_stress(m, self, state, state, state.time)
        force_kernels.launch_forces(m, self, state, state.particle_force)
        contact_kernels.launch_plane_contact(m, state, state.time, 0.0)
        state.force_valid = True

    def step(self, state_in: State, state_out: State, dt: float) -> None:
        """Advance from state_in (time t) to state_out (time t + dt)."""
        m = self.model
        if not state_in.force_valid:
            self.update_forces(state_in)
        t_new = state_in.time + dt
        integrate_kernels.launch_kick_drift(m, state_in, state_out, dt)
        correction_kernels.launch_correction(m, state_in.particle_damage, self.particle_dirty, self.particle_correction)
        stress_kernels.launch_stress(m, self, state_in, state_out, t_new)
        force_kernels.launch_forces(m, self, state_out, state_out.particle_force)
        wp.copy(state_out.particle_external_work, state_in.particle_external_work)
        contact_kernels.launch_plane_contact(m, state_out, t_new, dt)
        integrate_kernels.launch_kick(m, self, state_in, state_out, dt)
        state_out.time = t_new
        state_out.step = state_in.step + 1
        state_out.force_valid = True
