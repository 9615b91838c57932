"""The fault law (`damage_law = fault`): a crack plane per particle, fixed at its onset, that once its
cohesion is spent is a closed frictional fault (after Fei and Choo 2020, 2021; kernels/fault.py has the
equations).

A particle that meets its 3D Hoek-Brown criterion gets a crack normal (tensile in Griffith's tension
regime, else on Coulomb's plane of the crack's sliding friction, the conjugate that continues its
neighbours'); its stress is g(d) S_rock + (1 - g(d)) S_crack, the crack open (no traction across it,
the stress along it kept) or closed (the compression across it kept, the shear on it capped at
mu_r p_N, the slip kept per particle). d rises from 0 to 1 over `release_time` after onset (route (a)
of the issue "Faults that slide": elastic-brittle as the paper's law, the release taking its time).
Under `release = band` a tensile crack's d follows its opening instead (a crack band spending G_I per crack
area, cutting its neighbours' pairs across it from its onset; docs/fracture.md, the fault law, item 8).
A complete crack whose split stress meets the criterion again takes a second crack on another plane,
and a third failure makes the particle a granular point carrying its pressure only (`max_cracks`,
`granular`; kernels/fault.py, "A second crack").
The friction work is the ledger's own term (`friction_dissipation`). No particle leaves the sums; the
correction matrices stay the intact ones.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from gpdwarp.core.laws.base import CRACK_DAMAGE, DamageLaw, pair_ends, register_law
from gpdwarp.kernels import correction as correction_kernels
from gpdwarp.kernels import forces as force_kernels
from gpdwarp.kernels import fault as fault_kernels
from gpdwarp.kernels.material import RESIDUAL_FRICTION

# the release time tau_c in units of dx / c_R, the time a crack running at the Rayleigh speed takes to
# cross a particle: the physical floor of a particle's release (the particle law's). A longer release is a
# rate effect of its own: the stress overshoots the strength by about its rate times the release, so at 40 m/s
# the peak is 319.7 MPa over 10 crossings and 229.6 over 1 (the paper 189.42). With one crack per particle
# one crossing cascaded and locked (docs/fracture.md); with the second crack it loses its capacity cleanly.
# docs/fracture.md "The second crack and the release" has both measured.
RELEASE_CROSSINGS = 1.0
# how a crack takes its cohesion: linear over release_time (route (a)), by the cohesive phase field (route (b)),
# or (band) a tensile crack by its opening, dissipating G_I per crack area over a band of one particle
# (Bazant and Oh 1983), a shear crack linearly over release_time as route (a)
RELEASES = ("linear", "cohesive", "band")
# route (b)'s phase-field length in dx (the phase field law's, gpdwarp/core/laws/phasefield.py)
PHASE_FIELD_LENGTH_RATIO = 1.0
# the cracks drawn as crack faces (crack_points) from this damage on: the paper's reading of its pictures
CRACK_POINT_DAMAGE = 0.5
# the benchmarked state: a crack on this share of the particles, half released, at 45 degrees
BENCH_CRACK_FRACTION = 0.1


def coulomb_plane_angle(friction: float) -> float:
    """beta = 45 deg - phi / 2 [rad], tan phi = friction: the angle of Coulomb's plane to sigma_1."""
    return 0.25 * math.pi - 0.5 * math.atan(friction)


@register_law
class FaultLaw(DamageLaw):
    name = "fault"
    description = ("a crack plane per particle, released over release_time, then a closed frictional fault; "
                   "a second crack on another plane, then a granular point; a complete open crack leaves the sums "
                   "(Fei and Choo; kernels/fault.py)")
    options = {"release_time": None, "friction": None, "plane_angle": None, "obscuration_speed": 0.0,
               "release": "band", "mode_rule": "griffith", "cut_over_cracks": False, "residual_strength": 0.0,
               "discrete_bands": False, "max_cracks": 2, "granular": True, "release_open": None,
               "reform_cap": None}
    damage_title = "crack damage"
    damage_continuous = True
    ledger_names = ("friction_dissipation", "band_contact_energy")

    def __init__(self, solver, **options):
        super().__init__(solver, **options)
        model = solver.model
        n, d = model.particle_count, model.device
        self.cut_over_cracks = bool(self.cut_over_cracks)
        self.discrete_bands = bool(self.discrete_bands)
        # with cut_over_cracks or discrete_bands the force kernel skips the cut pairs, as for a law that
        # releases particles (the interaction factors stay 1: only the solver's cut pairs leave the sums)
        # release_open: a complete open tensile crack is released as the particle law releases a particle
        # (traction free, out of every sum, its neighbours' pairs across it cut and corrections re-formed);
        # by default under the linear release without cut_over_cracks or discrete_bands (docs/fracture.md)
        if self.release_open is None:
            self.release_open = self.release in ("linear", "band") and not (self.cut_over_cracks or self.discrete_bands)
        self.release_open = bool(self.release_open)
        self.releases_particles = self.cut_over_cracks or self.discrete_bands or self.release_open
        if self.release_open and (self.cut_over_cracks or self.discrete_bands):
            raise ValueError("release_open is not accepted with cut_over_cracks or discrete_bands: "
                             "release_open cuts the pairs across a released crack itself")
        if self.release == "band" and not self.release_open:
            raise ValueError("release = 'band' (the default) needs release_open: a band crack cuts the pairs across "
                             "it from its onset and leaves the sums once complete (docs/fracture.md); with "
                             "cut_over_cracks or discrete_bands set release = 'linear'")
        if self.release_open and self.release == "cohesive":
            raise ValueError(f"release_open is not accepted with release = {self.release!r}: only with linear or band")
        # reform_cap: a re-formed correction never raises a particle's energy at fixed displacement (kernels/fault.py,
        # "Re-forms that cannot add energy"); the re-forms it caps are release_open's
        if self.reform_cap is None:
            self.reform_cap = self.release_open
        self.reform_cap = bool(self.reform_cap)
        if self.reform_cap and not self.release_open:
            raise ValueError("reform_cap needs release_open: it caps the re-forms around the released cracks "
                             "(and the band's cuts), the only ones under the fault law that keep a strain offset")
        if self.cut_over_cracks and self.discrete_bands:
            raise ValueError("cut_over_cracks and discrete_bands are two ways to cut the pairs at a crack: "
                             "choose one (cut_over_cracks re-forms the correction, discrete_bands keeps it)")
        self.friction = float(RESIDUAL_FRICTION if self.friction is None else self.friction)
        # 1: one crack plane per particle for good (the law as first built); 2: a complete crack whose split
        # stress meets the criterion again takes a second crack, and a third failure makes the particle a
        # granular point (kernels/fault.py, "A second crack")
        self.max_cracks = int(self.max_cracks)
        if self.max_cracks not in (1, 2):
            raise ValueError(f"max_cracks = {self.max_cracks!r} is not accepted: 1 or 2")
        # with two cracks: a third failure makes the particle a granular point (True) or is impossible (False)
        self.granular = bool(self.granular)
        self.plane_angle = float(coulomb_plane_angle(self.friction) if self.plane_angle is None else self.plane_angle)
        if self.release_time is None:
            self.release_time = RELEASE_CROSSINGS * model.dx / model.material.rayleigh_wave_speed
        self.release_time = float(self.release_time)
        # each particle's crack: normal (reference frame, zero while intact), slip strain vector on its
        # plane, damage d, open (1) or closed (0), its friction work [J], and the strain of the last step
        # (the energy the return and the release take out of the explicit step)
        self.fault_normal = wp.zeros(n, dtype=wp.vec3, device=d)
        self.fault_slip = wp.zeros(n, dtype=wp.vec3, device=d)
        self.fault_damage = wp.zeros(n, dtype=float, device=d)
        self.fault_open = wp.zeros(n, dtype=wp.int32, device=d)
        self.friction_work = wp.zeros(n, dtype=float, device=d)
        self.fault_last_strain = wp.zeros(n, dtype=wp.mat33, device=d)
        # the second crack (max_cracks = 2): the stage (0 one crack, 1 two, 2 granular), its onset [s] and its
        # release (0..1), the second normal, crack 1's slip beside crack 2, crack 2's slip and whether it is open
        self.fault_stage = wp.zeros(n, dtype=wp.int32, device=d)
        self.fault_stage_time = wp.zeros(n, dtype=float, device=d)
        self.fault_stage_damage = wp.zeros(n, dtype=float, device=d)
        self.fault_normal2 = wp.zeros(n, dtype=wp.vec3, device=d)
        self.fault_slip1b = wp.zeros(n, dtype=wp.vec3, device=d)
        self.fault_slip2 = wp.zeros(n, dtype=wp.vec3, device=d)
        self.fault_open2 = wp.zeros(n, dtype=wp.int32, device=d)
        # the shear on the plane at onset [Pa]: with residual_strength > 0 a closed crack keeps that share of
        # it as a cohesion beside its friction (RFPA's residual strength, Tang 1997)
        self.residual_strength = float(self.residual_strength or 0.0)
        self.fault_peak_shear = wp.zeros(n, dtype=float, device=d)
        # route (b), release = cohesive: the phase field's damage of the cracked particles (this step's, the
        # last step's, a sweep buffer), the driving force H and its value at onset Y0 [J/m^3], over the
        # phase field's length l = dx (kernels/fault.py)
        if self.mode_rule not in fault_kernels.MODE_RULES:
            raise ValueError(f"mode_rule = {self.mode_rule!r} is not accepted: one of {', '.join(fault_kernels.MODE_RULES)}")
        if self.release not in RELEASES:
            raise ValueError(f"release = {self.release!r} is not accepted: one of {', '.join(RELEASES)}")
        self.cohesive = self.release == "cohesive"
        self.phase_length = PHASE_FIELD_LENGTH_RATIO * model.dx
        k = n if self.cohesive else 1
        self.fault_damage_previous = wp.zeros(k, dtype=float, device=d)
        self.fault_damage_scratch = wp.zeros(k, dtype=float, device=d)
        # release = band: a tensile crack's strength f [Pa] (fault_threshold) and the largest crack-normal
        # tension its uncracked rock has read [Pa] (fault_driving), from which its d follows (kernels/fault.py)
        self.band = self.release == "band"
        k = n if (self.cohesive or self.band) else 1
        self.fault_driving = wp.zeros(k, dtype=float, device=d)
        self.fault_threshold = wp.zeros(k, dtype=float, device=d)
        # obscuration (Denoual and Hild 2000): the time [s] the nearest crack's zone reaches each particle,
        # growing at obscuration_speed [m/s] from each onset (0: no obscuration)
        self.obscuration_speed = float(self.obscuration_speed or 0.0)
        m = n if self.obscuration_speed > 0.0 else 1
        self.fault_obscured = wp.full(m, 1.0e30, dtype=float, device=d)
        self.fault_obscured_next = wp.full(m, 1.0e30, dtype=float, device=d)
        # discrete bands: the tangential spring of each band pair [m], its length when cut [m], and each particle's half of its band
        # pairs' spring energy [J] (kernels/fault.py apply_band_contact)
        pairs = max(model.pair_count, 1) if self.discrete_bands else 1
        self.band_spring = wp.zeros(pairs, dtype=wp.vec3, device=d)
        self.band_rest = wp.zeros(pairs, dtype=float, device=d)
        self.band_energy = wp.zeros(n if self.discrete_bands else 1, dtype=float, device=d)
        # release_open: released (1) or not, and V psi of the particles about to be re-formed (-1: none)
        k = n if self.release_open else 1
        self.fault_released = wp.zeros(k, dtype=wp.int32, device=d)
        self.energy_before_reform = wp.full(k, -1.0, dtype=float, device=d)
        # reform_cap: each particle's strain offset (Green-Lagrange, the stress reads E - offset) and the strain
        # it read before a re-form
        c = n if self.reform_cap else 1
        self.fault_strain_offset = wp.zeros(c, dtype=wp.mat33, device=d)
        self.strain_before_reform = wp.zeros(c, dtype=wp.mat33, device=d)
        # the releases (and band onsets) so far, a device counter, and the count end_step has re-formed for;
        # the continuum's forces around a re-form (end_step)
        self.release_count = wp.zeros(1, dtype=wp.int32, device=d)
        self.releases_reformed = 0
        self.reform_forces = wp.zeros(k, dtype=wp.vec3, device=d)

    def step(self, solver, state_in, state_out, time, dt):
        solver.ensure_correction()
        if self.release_open:
            # what end_step left dirty (a band crack's onset in its own stress pass, or in update_forces'):
            # the neighbours' energy before, then the factors and corrections; nothing to do on most steps
            self._reform(solver, state_in, state_out)
        if self.cut_over_cracks:
            # the pairs over the cracks completed last step
            fault_kernels.launch_cut_pairs_over_cracks(solver.model, solver, self)
            # the correction over the pairs left
            correction_kernels.launch_correction(solver.model, solver)
        if self.discrete_bands:
            # the pairs between two complete cracks become frictional contacts (add_forces)
            fault_kernels.launch_cut_band_pairs(solver.model, solver, self, state_in, state_out)
        if self.obscuration_speed > 0.0:
            fault_kernels.launch_obscuration(solver.model, solver, self)
        if self.cohesive:
            fault_kernels.launch_cohesive_damage(solver.model, solver, state_in, self, dt)
        fault_kernels.launch_stress_fault(solver.model, solver, self, state_in, state_out, time)

    def end_step(self, solver, state):
        """release_open: the cracks released in this step leave the sums now, at the step's end, at fixed
        displacement and velocity, and the next step's first kick uses the forces of the re-formed state.
        Re-formed at the next step's stress pass instead (between its drift and its second kick), the
        energy the re-forming changes is booked at the drift's end while the kicks around it read the old
        and the new forces: an error of dt/2 v . (F_new - F_old) per re-form, which the crack band's
        releases (each at an opening of tens of microns its neighbours read) drove to -4.9% of the slow
        NSCB's ledger. The counter's read is a device sync on a GPU, once a step."""
        if not self.release_open:
            return
        count = int(self.release_count.numpy()[0])
        if count == self.releases_reformed:
            return
        self.releases_reformed = count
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
        """release_open: the energy of the particles about to be re-formed at state_out's displacement (the
        crack state of state_in's damage codes), the releases into the interaction factors, the corrections
        re-formed, and (reform_cap) the strain offsets of those whose energy the re-form would raise."""
        fault_kernels.launch_releases(solver.model, solver, self, state_in, state_out)
        correction_kernels.launch_correction(solver.model, solver)
        if self.reform_cap:
            fault_kernels.launch_reform_energy(solver.model, solver, self, state_in, state_out, after=True)

    def add_forces(self, solver, state, dt):
        if self.discrete_bands:
            fault_kernels.launch_band_contact(solver.model, solver, self, state, dt)

    def reset(self, solver, state):
        # the releases of a loaded state were re-formed before it was saved
        self.releases_reformed = int(self.release_count.numpy()[0])
        if self.release_open:
            # the interaction factors from the released particles (the correction re-cuts the pairs across them)
            wp.launch(fault_kernels.apply_releases, dim=solver.model.particle_count, inputs=[self.fault_released],
                      outputs=[solver.particle_interaction], device=solver.model.device)
        # the solver has cleared its cut pairs: the band pairs from the cracks (their springs are the law's)
        if self.discrete_bands:
            fault_kernels.launch_cut_band_pairs(solver.model, solver, self, state, state, restoring=True)

    def stress(self, solver, before, state):
        solver.ensure_correction()
        if self.release_open:
            self.energy_before_reform.fill_(-1.0)
        if self.cohesive:
            wp.copy(self.fault_damage_previous, self.fault_damage)
        fault_kernels.launch_stress_fault(solver.model, solver, self, before, state, state.time, stepping=False)

    def output_arrays(self):
        return {"fault_damage": self.fault_damage.numpy(), "fault_open": self.fault_open.numpy(),
                "fault_normal": self.fault_normal.numpy(), "fault_slip": self.fault_slip.numpy(),
                "friction_work": self.friction_work.numpy(), "fault_stage": self.fault_stage.numpy(),
                **({"band_energy": self.band_energy.numpy()} if self.discrete_bands else {})}

    # ---------------------------------------------------------------- hand-made states

    def set_cracks(self, state, particles, normal, damage: float) -> None:
        """Cracks by hand: the `particles` failed at t = 0 with crack normal `normal` (one vec3, or one per
        particle; reference frame) and damage `damage`, their slip zero."""
        particles = np.atleast_1d(np.asarray(particles))
        normals = np.broadcast_to(np.asarray(normal, np.float64), (len(particles), 3))
        for array, value in ((state.particle_damage, int(fault_kernels.FAULT_SHEAR)), (state.particle_damage_time, 0.0),
                             (self.fault_normal, normals / np.linalg.norm(normals, axis=1)[:, None]),
                             (self.fault_damage, damage), (self.fault_slip, 0.0)):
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
        open, or the solver cut it; else softened by its more damaged end, whose mode it takes."""
        owner, neighbour = pair_ends(model)
        d = host["fault_damage"]
        full_open = (d >= CRACK_DAMAGE) & (host["fault_open"] != 0)
        damage = host["particle_damage"]
        cut = ((d[owner] >= CRACK_DAMAGE) & (d[neighbour] >= CRACK_DAMAGE)) | full_open[owner] | full_open[neighbour]
        solver_cut = host.get("pair_broken")
        if solver_cut is not None:
            # the pairs the solver cut for good (cut_over_cracks, discrete_bands, the pairs across a released crack)
            cut = cut | (solver_cut[: model.pair_count] != 0)
        q = np.where(cut, 1.0, np.minimum(np.maximum(d[owner], d[neighbour]), 0.99))
        mode = np.where(d[owner] >= d[neighbour], damage[owner], damage[neighbour])
        return q, mode

    @classmethod
    def ledger_terms(cls, host):
        return {"friction_dissipation": float(np.sum(host["friction_work"], dtype=np.float64)),
                "band_contact_energy": float(np.sum(host["band_energy"], dtype=np.float64)) if "band_energy" in host else 0.0}
