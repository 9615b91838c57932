"""The fault law (`damage_law = fault`, the default): a crack plane per particle, fixed at its onset, that
once its cohesion is spent is a closed frictional fault (after Fei and Choo 2020, 2021; kernels/fault.py
has the stages, kernels/crack_stress.py the stress of a cracked particle).

A particle that meets its 3D Hoek-Brown criterion gets a crack normal (tensile in Griffith's tension
regime, and under `mode_rule = strength` also where its tension reaches the particle's uniaxial tensile
strength; else on Coulomb's plane of the rock's residual friction mu_r); its stress is g S_rock + (1 - g)
S_crack, the crack open (no traction across it, the stress along it kept) or closed (the compression
across it kept, the shear on it capped at mu_r p_N, the slip kept per particle). How the crack takes its
cohesion (`release`):

- `band` (the default): a tensile crack softens with its opening over a band of one particle, spending the
  rock's G_I per crack area (Bazant and Oh 1983), and cuts its neighbours' pairs across it from its onset;
  a shear crack as under `linear`; a band crack still softening whose particle meets the criterion again
  on another plane completes over `release_time` (overtaken: it must not carry what its plane does not cut);
  its width `band_width` (in dx) is an option;
- `linear`: d rises from 0 to 1 over `release_time` (dx / c_R, the time a crack at the Rayleigh speed takes
  to cross a particle), no fracture energy.

A complete crack whose stress meets the criterion again takes a second crack on another plane, and a third
failure makes the particle a granular point carrying its pressure only. A complete open tensile crack is a
free surface: released, it leaves every sum and its neighbours' corrections are re-formed (at the step's
end, `end_step`), never raising their energy at fixed displacement. The ledger books the friction work
(`friction_dissipation`) and the re-forming energy.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import CRACK_DAMAGE, DamageLaw, pair_ends, register_law
from gpdwarp.core.params import ParameterError
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import fault as fault_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels.crack_stress import BAND_WIDTH_RATIO

# the release time tau_c in units of dx / c_R (the physical floor of a particle's release, the particle law's).
# A longer release is a rate effect of its own: at 40 m/s the peak is 319.7 MPa over 10 crossings and 229.6 over
# 1 (the paper 189.42; docs/fracture.md "The second crack and the release").
RELEASE_CROSSINGS = 1.0
# how a crack takes its cohesion (module docstring)
RELEASES = ("band", "linear")
# the band widths accepted, in dx (the scenes' band_width parameter takes the same range)
BAND_WIDTHS = (0.5, 4.0)
# a failure's mode (kernels/fault.py, step 2): griffith, tensile in Griffith's regime only (the default, chosen by the
# scorecard: docs/fracture.md, "The mode in tension"); strength, also where the tension reaches the tensile strength
MODE_RULES = ("griffith", "strength")
# the cracks drawn as crack faces (crack_points) from this damage on: the paper's reading of its pictures
CRACK_POINT_DAMAGE = 0.5
# the benchmarked state: a crack on this share of the particles, half released, at 45 degrees
BENCH_CRACK_FRACTION = 0.1
# the options measured and not chosen, retired (their tables in docs/history.md): the value today's law
# behaves as (or the values it still takes: mode_rule's tension, retired, is not among them). A checkpoint
# whose law settings say otherwise resumes only at the commit that still had them.
RETIRED_SETTINGS = {"obscuration_speed": 0.0, "cohesive": False, "mode_rule": MODE_RULES, "cut_over_cracks": False,
                    "residual_strength": 0.0, "discrete_bands": False, "max_cracks": 2, "granular": True,
                    "release_open": True, "reform_cap": True}
RETIRED_AT = "2a62c33"


def coulomb_plane_angle(friction: float) -> float:
    """beta = 45 deg - phi / 2 [rad], tan phi = friction: the angle of Coulomb's plane to sigma_1."""
    return 0.25 * math.pi - 0.5 * math.atan(friction)


@register_law
class FaultLaw(DamageLaw):
    name = "fault"
    description = ("a crack plane per particle: a tensile crack softens with its opening (G_I per particle) or "
                   "linearly over release_time, then a closed frictional fault; a second crack, then a granular "
                   "point; a complete open crack leaves the sums (Fei and Choo; kernels/fault.py)")
    options = {"release": "band", "release_time": None, "mode_rule": "griffith", "band_width": None}
    releases_particles = True
    damage_title = "crack damage"
    damage_continuous = True
    ledger_names = ("friction_dissipation",)
    retired_settings = RETIRED_SETTINGS
    retired_at = RETIRED_AT

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        n, d = model.particle_count, model.device
        if self.release not in RELEASES:
            raise ParameterError(f"release = {self.release!r} is not accepted: one of {', '.join(RELEASES)}")
        if self.mode_rule not in MODE_RULES:
            raise ParameterError(f"mode_rule = {self.mode_rule!r} is not accepted: one of {', '.join(MODE_RULES)}")
        self.band = self.release == "band"
        # the crack band's width in dx (kernels/crack_stress.py BAND_WIDTH_RATIO unless set)
        if self.band_width is not None and not self.band:
            raise ParameterError(f"band_width = {self.band_width!r} is not accepted with release = {self.release!r}: it "
                                 f"is the crack band's width, an option of release = band only")
        if self.band_width is None:
            self.band_width = float(BAND_WIDTH_RATIO)
        self.band_width = float(self.band_width)
        if not BAND_WIDTHS[0] <= self.band_width <= BAND_WIDTHS[1]:
            raise ParameterError(f"band_width = {self.band_width!r} is not accepted: a width in particle spacings from "
                                 f"{BAND_WIDTHS[0]:g} to {BAND_WIDTHS[1]:g} (the crack band's h over dx)")
        # the rock's residual friction and Coulomb's plane of it
        self.friction = float(model.material.residual_friction)
        self.plane_angle = coulomb_plane_angle(self.friction)
        if self.release_time is None:
            self.release_time = RELEASE_CROSSINGS * model.dx / model.material.rayleigh_wave_speed
        self.release_time = float(self.release_time)
        # each particle's crack (kernels/fault.py Cracks: the names below are the checkpoints')
        vec, mat = wp.vec3, wp.mat33
        for name, dtype in (("fault_normal", vec), ("fault_slip", vec), ("fault_damage", float),
                            ("fault_open", wp.int32), ("friction_work", float), ("fault_last_strain", mat),
                            ("fault_stage", wp.int32), ("fault_stage_time", float), ("fault_stage_damage", float),
                            ("fault_normal2", vec), ("fault_slip1b", vec), ("fault_slip2", vec),
                            ("fault_open2", wp.int32), ("fault_released", wp.int32), ("fault_overtaken", wp.int32),
                            ("fault_strain_offset", mat), ("strain_before_reform", mat)):
            setattr(self, name, wp.zeros(n, dtype=dtype, device=d))
        # a band crack's strength and the largest crack-normal tension its rock has read [Pa]
        k = n if self.band else 1
        self.fault_threshold = wp.zeros(k, dtype=float, device=d)
        self.fault_driving = wp.zeros(k, dtype=float, device=d)
        # V psi of the particles about to be re-formed (-1: none)
        self.energy_before_reform = wp.full(n, -1.0, dtype=float, device=d)
        # 1 once a crack was released or a band crack begun since the last re-form (a flag every such particle
        # writes: concurrent launches on the CPU's host threads would lose a counter's increments); the
        # continuum's forces around a re-form (end_step)
        self.fault_reform_pending = wp.zeros(1, dtype=wp.int32, device=d)
        self.reform_forces = wp.zeros(n, dtype=wp.vec3, device=d)
        self.rock = fault_kernels.fault_rock(model, self)
        self.cracks = fault_kernels.fault_cracks(self)

    def step(self, solver, state_in, state_out, time, dt):
        solver.ensure_correction()
        # what end_step left dirty (a band crack's onset in the stress pass of update_forces): nothing on most steps
        self._reform(solver, state_in, state_out)
        fault_kernels.launch_stress_fault(solver.model, solver, self, state_in, state_out, time)

    def end_step(self, solver, state):
        """The cracks released (and the band cracks begun) in this step leave the sums now, at the step's end,
        at fixed displacement and velocity, and the next step's first kick uses the forces of the re-formed
        state. (Re-formed between the drift and the second kick instead, the kicks around it would read the
        old and the new forces: an error of dt/2 v . (F_new - F_old) per re-form, -4.9% of the slow NSCB's
        ledger under the band.) The flag's read is a device sync on a GPU, once a step."""
        if int(self.fault_reform_pending.numpy()[0]) == 0:
            return
        self.fault_reform_pending.zero_()
        model = solver.model
        # the continuum's forces out, the re-form, the re-formed forces in
        force_kernels.launch_forces(model, solver, state, self.reform_forces)
        wp.launch(fault_kernels.add_forces_scaled, dim=model.particle_count, inputs=[self.reform_forces, -1.0],
                  outputs=[state.particle_force], device=model.device)
        self._reform(solver, state, state)
        fault_kernels.launch_stress_fault(model, solver, self, solver.stress_pass_inputs(state), state, state.time,
                                          stepping=False)
        force_kernels.launch_forces(model, solver, state, self.reform_forces)
        wp.launch(fault_kernels.add_forces_scaled, dim=model.particle_count, inputs=[self.reform_forces, 1.0],
                  outputs=[state.particle_force], device=model.device)

    def _reform(self, solver, state_in, state_out):
        """The energy of the particles about to be re-formed at state_out's displacement (the crack state of
        state_in's damage codes), the releases into the interaction factors, the corrections re-formed, and the
        strain offsets of those whose energy the re-form would raise."""
        fault_kernels.launch_releases(solver.model, solver, self, state_in, state_out)
        correction_kernels.launch_correction(solver.model, solver)
        fault_kernels.launch_reform_energy(solver.model, solver, self, state_in, state_out, after=True)

    def reset(self, solver, state):
        # the releases of a loaded state were re-formed before it was saved (end_step cleared the flag)
        self.fault_reform_pending.zero_()
        # the interaction factors from the released particles (the correction re-cuts the pairs across them)
        wp.launch(fault_kernels.apply_releases, dim=solver.model.particle_count, inputs=[self.fault_released],
                  outputs=[solver.particle_interaction], device=solver.model.device)

    def stress(self, solver, before, state):
        solver.ensure_correction()
        self.energy_before_reform.fill_(-1.0)
        fault_kernels.launch_stress_fault(solver.model, solver, self, before, state, state.time, stepping=False)

    def output_arrays(self):
        return {"fault_damage": self.fault_damage.numpy(), "fault_open": self.fault_open.numpy(),
                "fault_normal": self.fault_normal.numpy(), "fault_slip": self.fault_slip.numpy(),
                "friction_work": self.friction_work.numpy(), "fault_stage": self.fault_stage.numpy(),
                "fault_overtaken": self.fault_overtaken.numpy()}

    # ---------------------------------------------------------------- hand-made states

    def set_cracks(self, state, particles, normal, damage: float) -> None:
        """Cracks by hand: the `particles` failed at t = 0 with crack normal `normal` (one vec3, or one per
        particle; reference frame) and damage `damage`, their slip zero."""
        particles = np.atleast_1d(np.asarray(particles))
        normals = np.broadcast_to(np.asarray(normal, np.float64), (len(particles), 3))
        for array, value in ((state.particle_damage, int(fault_kernels.FAULT_SHEAR)), (state.particle_damage_time, 0.0),
                             (self.fault_normal, normals / np.linalg.norm(normals, axis=1)[:, None]),
                             (self.fault_damage, damage), (self.fault_slip, 0.0), (self.fault_overtaken, 0)):
            host = array.numpy().copy()  # a copy on any device, assigned back
            host[particles] = value
            array.assign(host)

    def open_pore(self, solver, state, particle):
        """A released flaw: the particle fully cracked on a plane inclined at 45 degrees to the y axis (the
        ucs prism's load axis), the sliding crack of Ashby and Sammis's wing-crack model (a particle with
        one crack plane still carries what a fault carries, so the law's defect is a flaw, not a cavity)."""
        self.set_cracks(state, particle, (1.0, 1.0, 0.0), 1.0)
        solver.reset_caches(state)

    def prepare_benchmark(self, solver, state):
        """Every k-th particle (BENCH_CRACK_FRACTION) cracked at 45 degrees, half released."""
        n = solver.model.particle_count
        self.set_cracks(state, np.arange(0, n, int(round(1.0 / BENCH_CRACK_FRACTION))), (1.0, 1.0, 0.0), 0.5)

    # ---------------------------------------------------------------- host side

    @classmethod
    def damage_field(cls, model, host):
        return host["fault_damage"].astype(np.float32)

    @classmethod
    def frame_fields(cls, model, host):
        """`crack_normal` (reference frame; zero where intact), `crack_open` (1 open, 0 closed or intact),
        `crack_slip` (the slip strain's size on the plane) and `crack_stage` (0 one crack or intact, 1 a
        second crack, 2 a granular point)."""
        cracked = (host["particle_damage"] != 0)[:, None]
        return {"crack_normal": np.where(cracked, host["fault_normal"], 0.0).astype(np.float32),
                "crack_open": np.where(cracked[:, 0], host["fault_open"], 0).astype(np.int32),
                "crack_slip": np.linalg.norm(host["fault_slip"], axis=1).astype(np.float32),
                "crack_stage": host["fault_stage"].astype(np.int32)}

    @classmethod
    def crack_points(cls, model, host):
        """The cracked particles at crack damage >= CRACK_POINT_DAMAGE (the paper's reading of its pictures),
        each as a point at its current position [m] with its first crack's normal in the current frame
        (F^-T n, normalised), its mode (1 tensile, 2 shear), its onset time [s], its damage, whether it is
        open, its stage (1: a second crack, 2: a granular point): the renders draw each as a crack-face disc
        in the crack's plane, blue where tensile and magenta where shear."""
        d = host["fault_damage"]
        sel = np.flatnonzero((host["particle_damage"] != 0) & (d >= CRACK_POINT_DAMAGE))
        x = model.reference_positions_host[sel].astype(np.float64) + host["particle_displacement"][sel]
        n = host["fault_normal"][sel].astype(np.float64)
        F = host.get("particle_deformation_gradient")
        if F is not None and len(sel):
            n = np.einsum("pji,pj->pi", np.linalg.inv(F[sel].astype(np.float64)), n)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        return {"points": x, "normal": n.astype(np.float32),
                "mode": host["particle_damage"][sel].astype(np.int32),
                "facet_time": host["particle_damage_time"][sel].astype(np.float32),
                "damage": d[sel].astype(np.float32),
                "open": host["fault_open"][sel].astype(np.int32),
                "stage": host["fault_stage"][sel].astype(np.int32)}

    @classmethod
    def pair_state(cls, model, host):
        """A pair is cut where both ends are fully cracked (d >= CRACK_DAMAGE), or one is and its crack is
        open, or the solver cut it (across a released or band crack); else softened by its more damaged end,
        whose mode it takes."""
        owner, neighbour = pair_ends(model)
        d = host["fault_damage"]
        full_open = (d >= CRACK_DAMAGE) & (host["fault_open"] != 0)
        damage = host["particle_damage"]
        cut = ((d[owner] >= CRACK_DAMAGE) & (d[neighbour] >= CRACK_DAMAGE)) | full_open[owner] | full_open[neighbour]
        solver_cut = host.get("pair_broken")
        if solver_cut is not None:
            cut = cut | (solver_cut[: model.pair_count] != 0)
        q = np.where(cut, 1.0, np.minimum(np.maximum(d[owner], d[neighbour]), 0.99))
        mode = np.where(d[owner] >= d[neighbour], damage[owner], damage[neighbour])
        return q, mode

    @classmethod
    def ledger_terms(cls, host):
        return {"friction_dissipation": float(np.sum(host["friction_work"], dtype=np.float64))}
