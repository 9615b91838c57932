"""GPDSolver: advances a State by one explicit step; it never writes files."""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import warp as wp

from gpdwarp.core.laws import DEFAULT_DAMAGE_LAW, law_class
from gpdwarp.core.model import Model
from gpdwarp.core.state import State
from gpdwarp.kernels import contact as contact_kernels
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels import integrate as integrate_kernels
from gpdwarp.kernels import pressure as pressure_kernels

# dt = CFL_FACTOR * dx / c_p. Explicit SPH with h = 1.2 dx and the plane penalty of
# model.PLANE_PENALTY_FACTOR is stable up to about 0.5 (measured by tests/test_stability.py);
# 0.3 keeps a margin for fragments in contact and large rotations.
CFL_FACTOR = 0.3

CONTACT_CHECK_INTERVAL = 20

# Ganzenmueller's hourglass coefficient (dimensionless, with our kernel normalisation); 0.1 is
# TrixiParticles' default for the same formula. It vanishes for affine fields.
HOURGLASS_ALPHA = 0.1
# Monaghan viscosity: linear term only. Its stress is about alpha rho c_p h strain-rate, 3 MPa
# at 667 /s and dx = 2 mm (under 2% of the peak stress there), yet it damps the ringing
# released when particles fail.
VISCOSITY_ALPHA = 0.2
VISCOSITY_BETA = 0.0


def default_threads() -> int:
    env = os.environ.get("GPDWARP_THREADS")
    if env:
        return max(1, int(env))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


class GPDSolver:
    """Total-Lagrangian GPD with corrected kernel gradients and a damage law.

    The solver holds what every law shares: the correction matrices L, the forces' A = P L, the
    interaction factors f and the cut pairs that a law releasing particles writes (ones and none
    under the others), the stabilisation's powers, the failure counter and particle contact. What
    a failure does is the law's (gpdwarp/core/laws/): its arrays, its damage update and stress pass.

    Args:
        model: the reference configuration.
        damage: evaluate the 3D Hoek-Brown criterion (elastic-brittle damage); False: elastic rock
            (the `none` law), whatever damage_law says.
        damage_law: what a failure does, a registered law's name (gpdwarp.core.laws.DAMAGE_LAWS;
            default DEFAULT_DAMAGE_LAW).
        contact: particle-particle contact for damaged and separated particles (default: on
            when the law checks failure). It starts once the first particle has failed: the damage
            counter is read every CONTACT_CHECK_INTERVAL steps, so the step path stays free of host syncs.
        hourglass_alpha, viscosity_alpha, viscosity_beta: numerical stabilisation (see constants).
        threads: host threads for the pair kernels on the CPU (kernels/launch.py); default the
            GPDWARP_THREADS environment variable, else the number of cores available. Results
            are bit-identical for any value.
        law_options: the law's own options (DamageLaw.options: release_time of the particle law,
            release of the fault law, ...). An option the law does not have is refused unless
            it is off (False or None), so a scene may pass its options whatever the law.
    """

    def __init__(
        self,
        model: Model,
        damage: bool = False,
        damage_law: str | None = None,
        contact: bool | None = None,
        hourglass_alpha: float = HOURGLASS_ALPHA,
        viscosity_alpha: float = VISCOSITY_ALPHA,
        viscosity_beta: float = VISCOSITY_BETA,
        threads: int | None = None,
        **law_options,
    ):
        self.model = model
        name = (DEFAULT_DAMAGE_LAW if damage_law is None else str(damage_law)) if damage else "none"
        law_cls = law_class(name)
        self.damage_law = name
        self.hourglass_alpha = float(hourglass_alpha)
        self.viscosity_alpha = float(viscosity_alpha)
        self.viscosity_beta = float(viscosity_beta)
        self.threads = default_threads() if threads is None else max(1, int(threads))
        n, d = model.particle_count, model.device
        self.particle_correction = wp.zeros(n, dtype=wp.mat33, device=d)
        self.particle_dirty = wp.ones(n, dtype=wp.int32, device=d)
        self.particle_pk1_corrected = wp.zeros(n, dtype=wp.mat33, device=d)
        self.particle_viscous_power = wp.zeros(n, dtype=float, device=d)
        self.particle_hourglass_power = wp.zeros(n, dtype=float, device=d)
        # interaction factor f per particle: at the step's time (read by the pair sums) and
        # after this step's failures (read by the force kernel); ones unless the law releases particles
        self.particle_interaction = wp.ones(n, dtype=float, device=d)
        self.particle_interaction_out = wp.ones(n, dtype=float, device=d)
        # pairs cut by released particles (kernels/correction.py); a function of the damage
        # history, rebuilt from it on restart
        self.pair_broken = wp.zeros(max(model.pair_count, 1), dtype=wp.uint8, device=d)
        # particles that cut the pairs across them while still in the sums (the fault law's band cracks,
        # kernels/correction.py): zeros unless the law sets them
        self.particle_cuts = wp.zeros(n, dtype=wp.int32, device=d)
        # 1 once any particle has failed (every onset writes it: a flag, not a count, since the concurrent launches
        # of the CPU's host threads would lose a counter's increments; kernels/launch.py)
        self.damage_counter = wp.zeros(1, dtype=wp.int32, device=d)
        self._correction_formed = False
        self.law = law_cls(self, **{k: v for k, v in law_options.items()
                                    if k in law_cls.options or v not in (None, False)})
        self.contact_enabled = self.law.checks_failure if contact is None else bool(contact)
        self.contact_active = False
        if self.contact_enabled:
            self.particle_position = wp.zeros(n, dtype=wp.vec3, device=d)
            # a grid of about one cell per particle: a fixed 128^3 grid costs ~1 ms per rebuild
            # on the CPU whatever the particle count
            dim = int(min(128, max(8, round(2.0 * n ** (1.0 / 3.0)))))
            self.contact_grid = wp.HashGrid(dim, dim, dim, device=d)

    @property
    def damage_enabled(self) -> bool:
        """Whether the law evaluates the failure criterion (False only for `none`)."""
        return self.law.checks_failure

    def arrays(self) -> dict[str, wp.array]:
        """Every device array of the solver and its law by name (checkpoints)."""
        own = {k: v for k, v in vars(self).items() if isinstance(v, wp.array) and not k.startswith("_")}
        return {**own, **self.law.arrays()}

    def settings(self) -> dict:
        """The solver's and its law's scalar settings (config.json, checkpoints)."""
        own = {k: v for k, v in vars(self).items()
               if isinstance(v, (bool, int, float, str)) and not k.startswith("_")}
        return {**own, **self.law.settings()}

    def output_arrays(self) -> dict:
        """Host views of the solver-owned arrays that outputs read: the pairs cut by released
        particles (derived from the damage), the interaction factors (0: out of every sum) and what the law's
        host side reads (DamageLaw.output_arrays). Copy them before the next step."""
        return {"pair_broken": self.pair_broken.numpy(), "particle_interaction": self.particle_interaction.numpy(),
                **self.law.output_arrays()}

    def stable_time_step(self) -> float:
        """CFL-limited step [s] from the P-wave speed."""
        return CFL_FACTOR * self.model.dx / self.model.material.p_wave_speed

    def invalidate_correction(self) -> None:
        """Recompute every correction matrix before the next step (after loading a state)."""
        self.particle_dirty.fill_(1)

    def ensure_correction(self) -> None:
        """For the laws that keep the intact configuration's correction matrices: formed once (and
        again after reset_caches)."""
        if not self._correction_formed:
            self.particle_dirty.fill_(1)
            correction_kernels.launch_correction(self.model, self)  # clears the flags
            self._correction_formed = True

    @staticmethod
    def stress_pass_inputs(state: State) -> SimpleNamespace:
        """Copies of the arrays a stress pass at `state` without advancing time reads (damage, its time,
        stress, re-forming energy, strain energy, damage dissipation): the pass reads the damage of every
        neighbour, so it must not read the arrays it writes."""
        return SimpleNamespace(particle_damage=wp.clone(state.particle_damage),
                               particle_damage_time=wp.clone(state.particle_damage_time),
                               particle_stress=wp.clone(state.particle_stress),
                               particle_reform_energy=wp.clone(state.particle_reform_energy),
                               particle_strain_energy=wp.clone(state.particle_strain_energy),
                               particle_damage_dissipation=wp.clone(state.particle_damage_dissipation))

    def update_forces(self, state: State) -> None:
        """Stress and forces at the state's displacement, without advancing time."""
        m = self.model
        self.law.stress(self, self.stress_pass_inputs(state), state)
        force_kernels.launch_forces(m, self, state, state.particle_force)
        contact_kernels.launch_plane_contact(m, state, state.time, 0.0)
        contact_kernels.launch_cylinder_contact(m, state, state.time, 0.0)
        pressure_kernels.launch_pressure(m, state, state, state.time)
        self._update_contact_activity(state)
        if self.contact_active:
            contact_kernels.launch_particle_contact(m, self, state)
        state.force_valid = True

    def _update_contact_activity(self, state: State) -> None:
        if self.contact_enabled and not self.contact_active:
            self.contact_active = bool(np.any(state.particle_damage.numpy() != 0))

    def step(self, state_in: State, state_out: State, dt: float) -> None:
        """Advance from state_in (time t) to state_out (time t + dt): kick-drift, the law's damage
        update and stress pass, forces, bar ends, plane, cylinder and particle contact, kick, the law's end of step."""
        m = self.model
        if not state_in.force_valid:
            self.update_forces(state_in)
        t_new = state_in.time + dt
        integrate_kernels.launch_kick_drift(m, state_in, state_out, dt)
        self.law.step(self, state_in, state_out, t_new, dt)
        force_kernels.launch_forces(m, self, state_out, state_out.particle_force)
        wp.copy(state_out.particle_external_work, state_in.particle_external_work)
        contact_kernels.launch_bar_planes(m, state_in, state_out, t_new, dt)
        contact_kernels.launch_plane_contact(m, state_out, t_new, dt, previous=state_in)
        contact_kernels.launch_cylinder_contact(m, state_out, t_new, dt, previous=state_in)
        pressure_kernels.launch_pressure(m, state_in, state_out, t_new)
        if self.contact_enabled and not self.contact_active and (state_in.step + 1) % CONTACT_CHECK_INTERVAL == 0:
            self.contact_active = int(self.damage_counter.numpy()[0]) > 0
        if self.contact_active:
            contact_kernels.launch_particle_contact(m, self, state_out)
        integrate_kernels.launch_kick(m, self, state_in, state_out, dt)
        state_out.time = t_new
        state_out.step = state_in.step + 1
        state_out.force_valid = True
        self.law.end_step(self, state_out)

    def reset_caches(self, state: State) -> None:
        """After loading a state (restart): cut pairs, correction matrices and contact activity from its damage."""
        self.pair_broken.zero_()
        self.invalidate_correction()
        self._correction_formed = False
        self.contact_active = False
        self._update_contact_activity(state)
        self.law.reset(self, state)
