"""The fault law (`damage_law = fault`): a crack plane per particle that, once its cohesion is spent, is a
closed frictional fault (after Fei and Choo 2020, CMAME 369, 113265, and 2021, CMAME 376, 113655).

Everything here is in the reference frame of the total-Lagrangian solver (Green-Lagrange strain E,
second Piola-Kirchhoff stress S), so a crack's normal n, fixed at its onset, turns with the particle
and the law is objective without a spin term.

**Onset and plane** (`fault_plane`). An intact breakable particle whose stress meets its 3D
Hoek-Brown criterion gets a crack normal n for good. Mode (`mode_rule`): `griffith` (the default)
tensile in Griffith's (1924) regime of a crack under compression, s3 < 0 and s1 + 3 s3 <= 0 (s1 >= s2 >=
s3 compression positive); `tension` (the other laws' rule) tensile when the tension s3 < 0 reaches
TENSILE_MODE_FRACTION (half) of the particle's uniaxial tensile strength, the failure near the
criterion's tension cut-off, whatever the compression along it (in the ucs prism it makes axial cracks
that carry the load: docs/fracture.md). In the ucs prism at 120 MPa a first failure has s3 of
about -3 MPa, under half of the 6.9 MPa: shear by either rule. Tensile: n along the most tensile
principal direction; else shear, n in the plane
of the largest and least principal directions at theta = 90 deg - beta from sigma_1, beta the
plane's angle to sigma_1. beta defaults to Coulomb's plane of the crack's own sliding friction,
45 deg - phi_r / 2 with tan phi_r = mu_r (29.5 deg for mu_r = 0.6; Fei and Choo's choice); the
Hoek-Brown tangent at zero confinement (phi = 61 deg, beta = 15 deg) keeps the axial load along
the cracks (docs/fracture.md). Of the two conjugate planes, the one whose normal continues the
damaged neighbours' (kernels/facets.py facet_score; ties by the particle's index).

**Stress** (`fault_stress`): S = g(d) S_b + (1 - g(d)) S_c, S_b = C : E the intact rock's, S_c the
crack's. With t = S_b n, t_n = n . t, t_t = t - t_n n:
- open (t_n > 0: the crack's own opening w_n = t_n / (lambda + 2 mu) is positive): no traction
  across the plane, the stress along it kept, S_c = P S_b P - lambda / (lambda + 2 mu) t_n P,
  P = I - n n: the stress of the rock with the crack opened and slid freely (the minimum of the
  energy over the crack's displacement jump); psi_c = psi_b - t_n^2 / (2 (lambda + 2 mu)) - |t_t|^2 / (2 mu);
- closed: the crack carries the normal compression in full and a shear traction t_t - mu s,
  s the slip strain vector on the plane (the crack's jump over its band, E_s = sym(n (x) s),
  s . n = 0, kept per particle): stick while |t_t - mu s| <= mu_r p_N, p_N = -t_n; slip beyond, s
  returned so that the shear traction is mu_r p_N exactly along the slip. S_c = S_b - mu (n (x) s +
  s (x) n), psi_c = psi_b - t_t . s + mu |s|^2 / 2. While open, s follows the free jump (s = t_t / mu,
  no energy at fixed strain), so a crack that closes again sticks where it closed.
So a fully damaged particle carries what a closed frictional fault carries, no more, no less.

**Release** (route (a), `release_damage`): d rises linearly from 0 to 1 over the release time tau_c
after onset (g = 1 - d), no fracture energy; the crack is then a frictional fault.

**Release, route (b)** (`release = cohesive`, after Wu 2017's phase-field cohesive zone model with
Fei and Choo's driving forces): d follows the phase-field equation of the particles that have a crack,

    (G / (pi l)) (2 - 2 d - 2 l^2 lap d) = -g'(d) H,   g(d) = (1 - d)^2 / ((1 - d)^2 + M d (1 - d / 2)),

(Wu's linear softening: alpha(d) = 2 d - d^2, c0 = pi, p = -1/2), M = 2 G / (pi l Y0) so that d starts
exactly at the particle's onset whatever l (-g'(0) Y0 = 2 G / (pi l)): Y0 the driving force at onset,
H >= Y0 its history. Mode I: H = max over time of t_n^2 / (2 (lambda + 2 mu)), G = G_I; mode II (Palmer
and Rice): H = Y0 + W, Y0 = (tau_p - tau_r)^2 / (2 mu) at onset and W the slip work integral of
(tau - tau_r) |d gamma| on the plane since (tau the intact rock's shear on it, gamma the strain's shear on
it), G = G_II; for Wu's M this makes L = mu G_II / (tau_p - tau_r)^2 the process zone (E' G_I / sigma_t^2
in tension). The equation is solved by JACOBI_SWEEPS sweeps a step (`solve_cohesive_damage`: a bisection
for each particle's d with its neighbours' held), d never falling and rising by at most dt / tau_c a
step (delay damage, Allix and Deu 1997). The Laplacian is the phase field's (kernels/phasefield.py,
Brookshaw's SPH form); particles with no crack keep d = 0 (they have no plane to degrade on).

**Obscuration** (an option, `obscuration_speed` > 0; Denoual and Hild 2000): a crack obscures a zone
around it that grows at obscuration_speed from its onset, and no new crack nucleates inside it: a
failure there only continues a neighbour's crack in its plane (it lies within half a spacing of the
plane and takes its normal, `continued_plane`), else the crack beside it shields it and it does not
fail. Each particle's obscuration time T (when the nearest zone reaches it) follows the eikonal
update T_i = min(T_i, T_j + |X_ij| / v) over its neighbours once per step (`propagate_obscuration`;
exact while the zones grow by less than a support radius a step, 30 km/s here), seeded by the onsets.

**Released open cracks** (`release_open`, on by default under route (a)). A smeared crack's opening is
read by its neighbours through their pairs to it and over it as strain of their own, so an open band
widens by its neighbours. A first crack that is tensile, complete (d = 1) and open is therefore
released as the particle law releases a particle (compute_stress_fault): its stress along the plane is
dissipated at once, from the next step its interaction factor is 0 (`apply_releases`), it leaves every
sum, its neighbours' pairs across it are cut and their corrections re-formed (kernels/correction.py),
and the energy the re-forming adds at fixed displacement is booked as re-forming energy against the
energy before it (`reform_energy`). Closed and shear cracks, and particles past their first
crack, stay the split's.

**Re-forms that cannot add energy** (`reform_cap`, an option with release_open). A re-formed correction
reads a particle's strain from fewer pairs at the same displacement; where the pairs left span the
neighbourhood badly (the correction clamped, kernels/correction.py) it reads more strain than before and
the re-form adds energy from nowhere (the crack band's re-forms added 0.45 J against 0.65 J of work between
the bars: docs/fracture.md, the fault law, item 8). Under reform_cap a particle whose energy the re-form
would raise keeps the strain it read before (`reform_energy`, after the re-form): its strain offset E_0 takes the jump, and from
then on its stress reads E - E_0. The energy at fixed displacement is then unchanged by the re-form (to
rounding); where the re-form lowers it (a crack's opening no longer read as strain) it falls as before and
is booked as re-forming energy. E_0 is a Green-Lagrange strain, so the law stays objective; the forces
stay those of the energy (A = F S L with S at E - E_0).

**Energy.** Per step, at the step's strain E and from the last step's state: first the slip return
at the old d (friction), then the new d at the new slip (damage). Each frees energy at fixed E; the
explicit step's second half-kick already uses the new stress, so each books V [psi_before - psi_after - 0.5 (S_before - S_after) : (E - E_n)],
E_n the last step's strain: the friction work into `friction_work` (the ledger's own term), the rest
into the damage dissipation. At fixed E the slip return lowers psi (it is a return onto a convex
set at fixed normal traction), and so does d as long as the crack holds less energy than the rock.
"""

import warp as wp

from gpdwarp.kernels.correction import across
from gpdwarp.kernels.facets import facet_score, oriented_normal, principal_axes
from gpdwarp.kernels.launch import launch_split, launch_sweeps
from gpdwarp.kernels.material import TENSILE_MODE_FRACTION, cauchy_stress, failure_mode, saint_venant_kirchhoff_stress
from gpdwarp.kernels.stress import bonded_gradient_sum, kept_law_inputs, kept_law_outputs, strain_and_stress

wp.set_module_options({"enable_backward": False})

# modes written to the state's damage code
FAULT_TENSILE = wp.constant(1)
FAULT_SHEAR = wp.constant(2)
# a crack counts as complete (option cut_over_cracks: the pairs over it are cut) from this damage on
CRACK_COMPLETE = 0.95
# how a failure's mode is chosen (fault_plane)
MODE_BY_TENSION = wp.constant(0)
MODE_GRIFFITH = wp.constant(1)
MODE_RULES = ("tension", "griffith")
# a particle's crack counts as open in the outputs (and separates its pairs) from this opening on:
# its normal traction t_n against the tensile strength's scale (1e-6 of sigma_t: any tension)
OPEN_TOLERANCE = 1.0e-6


# relative margin on Griffith's regime boundary for float32 principal stresses: 100 ulp of the stress scale
GRIFFITH_BOUNDARY_ROUNDING = wp.constant(1.0e-5)


@wp.func
def fault_plane(i: int, S: wp.mat33, plane_angle: float, tensile_strength: float, mode_rule: int,
                neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                damage: wp.array[wp.int32], normal: wp.array[wp.vec3]):
    """(mode, n) of particle i failing at the tension-positive stress S [Pa] (its principal axes in the
    reference frame). Mode: MODE_BY_TENSION, tensile when the most tensile principal stress reaches
    TENSILE_MODE_FRACTION of the particle's uniaxial tensile strength [Pa] (the failure is near the
    criterion's tension cut-off; the other laws' rule, kernels/material.py onset_mode); MODE_GRIFFITH,
    Griffith's regimes (tensile where s3 < 0 and s1 + 3 s3 <= 0). Tensile: n along the most tensile
    direction; shear: n at 90 deg - plane_angle [rad] from the most compressive one, of the conjugate pair
    the one that continues the damaged neighbours' normals."""
    t_max, t_min, axis_max, axis_min = principal_axes(S)
    # compression positive: s1 = -t_min, s3 = -t_max
    tensile = t_max >= TENSILE_MODE_FRACTION * tensile_strength
    if mode_rule == MODE_GRIFFITH:
        # The boundary s1 + 3 s3 = 0 is the tensile regime's: on it Griffith's critical crack lies along
        # sigma_1 (cos 2 psi = (s1 - s3) / (2 (s1 + s3)) = 1), a tensile crack. The Brazilian disc's centre
        # (s1 = 3 sigma_t, s3 = -sigma_t) sits on it, and the float32 rounding of the principal stresses
        # (wp.eig3, a few 1e-7 of the stress scale) must not move it off: without this margin 743 of 2000
        # random orientations of that state cracked in shear, on Coulomb's plane (tests/test_fault_law.py).
        tensile = t_max > 0.0 and -t_min - 3.0 * t_max <= GRIFFITH_BOUNDARY_ROUNDING * (3.0 * t_max - t_min)
    if tensile:
        return FAULT_TENSILE, oriented_normal(axis_max)
    theta = 0.5 * wp.pi - plane_angle
    a = wp.cos(theta) * axis_min
    b = wp.sin(theta) * axis_max
    n_plus = oriented_normal(a + b)
    n_minus = oriented_normal(a - b)
    s_plus = facet_score(i, n_plus, neighbour_offsets, neighbour_indices, damage, normal)
    s_minus = facet_score(i, n_minus, neighbour_offsets, neighbour_indices, damage, normal)
    n = n_minus
    if s_plus > s_minus or (s_plus == s_minus and wp.randi(wp.rand_init(20261219, i)) % 2 == 0):
        n = n_plus
    return FAULT_SHEAR, n


@wp.func
def continued_plane(i: int, dx: float, reference_position: wp.array[wp.vec3], neighbour_offsets: wp.array[wp.int32],
                    neighbour_indices: wp.array[wp.int32], damage: wp.array[wp.int32], normal: wp.array[wp.vec3]):
    """(mode, n) of the crack of particle i continuing the nearest older crack among its neighbours in whose
    plane it lies (|n_q . (X_i - X_q)| <= dx / 2), or (0, 0) when it lies in none."""
    Xi = reference_position[i]
    best = float(1.0e30)
    mode = int(0)
    n_best = wp.vec3(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        q = neighbour_indices[k]
        if damage[q] == 0:
            continue
        n = normal[q]
        rel = Xi - reference_position[q]
        if wp.abs(wp.dot(rel, n)) <= 0.5 * dx:
            r = wp.dot(rel, rel)
            if r < best:
                best = r
                mode = damage[q]
                n_best = n
    return mode, n_best


@wp.kernel
def propagate_obscuration(
    particle_offset: int,
    reference_position: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    obscured_in: wp.array[float],
    inverse_speed: float,
    # outputs
    obscured_out: wp.array[float],
):
    """T_i = min(T_i, T_j + |X_ij| / v) over the neighbours j: the time the nearest obscuration zone reaches i."""
    i = wp.tid() + particle_offset
    t = obscured_in[i]
    Xi = reference_position[i]
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        t = wp.min(t, obscured_in[j] + wp.length(Xi - reference_position[j]) * inverse_speed)
    obscured_out[i] = t


def launch_obscuration(model, solver, law):
    """One eikonal update of the law's obscuration times (double-buffered, so any thread count gives the
    same times)."""
    launch_split(propagate_obscuration, model, solver.threads,
                 inputs=[model.particle_reference_position, model.neighbour_offsets, model.neighbour_indices,
                         law.fault_obscured, 1.0 / law.obscuration_speed],
                 outputs=[law.fault_obscured_next])
    law.fault_obscured, law.fault_obscured_next = law.fault_obscured_next, law.fault_obscured


@wp.kernel
def cut_pairs_over_cracks(
    reference_position: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    fault_damage: wp.array[float],
    crack_damage: float,
    # outputs
    particle_dirty: wp.array[wp.int32],
    pair_broken: wp.array[wp.uint8],
):
    """Option cut_over_cracks: for each flagged particle i (a neighbour's crack completed), its pairs (i, k)
    that reach over a fully cracked neighbour j (j sees them under an obtuse angle, the Gabriel test of
    kernels/correction.py) are cut for good, so that i's strain is no longer read across the crack's slip;
    the flag stays for kernels/correction.py to re-form L_i over the pairs left."""
    i = wp.tid()
    if particle_dirty[i] == 0:
        return
    start = neighbour_offsets[i]
    end = neighbour_offsets[i + 1]
    xi = reference_position[i]
    for k in range(start, end):
        if pair_broken[k] != wp.uint8(0):
            continue
        xk = reference_position[neighbour_indices[k]]
        for q in range(start, end):
            j = neighbour_indices[q]
            if q != k and fault_damage[j] >= crack_damage:
                if across(xi, xk, reference_position[j]):
                    pair_broken[k] = wp.uint8(1)
                    break


def launch_cut_pairs_over_cracks(model, solver, law):
    wp.launch(cut_pairs_over_cracks, dim=model.particle_count,
              inputs=[model.particle_reference_position, model.neighbour_offsets, model.neighbour_indices,
                      law.fault_damage, CRACK_COMPLETE],
              outputs=[solver.particle_dirty, solver.pair_broken], device=model.device)


@wp.func
def crack_stress(Sb: wp.mat33, psi_b: float, n: wp.vec3, slip: wp.vec3, lame_lambda: float, shear_modulus: float,
                 friction: float, cohesion: float, slide: int):
    """(S_c, psi_c, slip_new, open) of the crack part at the intact stress Sb [Pa] and energy density psi_b
    [J/m^3], normal n and slip strain `slip` (module docstring); slide = 0 keeps the slip (no return)."""
    t = Sb * n
    tn = wp.dot(t, n)
    tt = t - tn * n
    eye = wp.identity(n=3, dtype=float)
    if tn > 0.0:
        cn = lame_lambda + 2.0 * shear_modulus
        P = eye - wp.outer(n, n)
        Sc = P * Sb * P - (lame_lambda / cn * tn) * P
        psi_c = psi_b - 0.5 * tn * tn / cn - 0.5 * wp.dot(tt, tt) / shear_modulus
        return Sc, psi_c, tt / shear_modulus, 1
    s = slip
    if slide != 0:
        tau = tt - shear_modulus * s
        size = wp.length(tau)
        cap = friction * (-tn) + cohesion
        if size > cap:
            s = s + ((size - cap) / (shear_modulus * size)) * tau
    Sc = Sb - shear_modulus * (wp.outer(n, s) + wp.outer(s, n))
    psi_c = psi_b - wp.dot(tt, s) + 0.5 * shear_modulus * wp.dot(s, s)
    return Sc, psi_c, s, 0


@wp.func
def fault_stress(Sb: wp.mat33, psi_b: float, g: float, n: wp.vec3, slip: wp.vec3, lame_lambda: float,
                 shear_modulus: float, friction: float, cohesion: float, slide: int):
    """(S, psi, slip_new, open) of a cracked particle: g S_b + (1 - g) S_c and its energy density."""
    Sc, psi_c, s, is_open = crack_stress(Sb, psi_b, n, slip, lame_lambda, shear_modulus, friction, cohesion, slide)
    return g * Sb + (1.0 - g) * Sc, g * psi_b + (1.0 - g) * psi_c, s, is_open


# A second crack (max_cracks = 2, the kinematics of Fei and Choo 2021's double phase field). A particle whose
# first crack is complete and whose split stress meets its criterion again takes a second crack on another
# plane (stage 1); one whose two cracks are complete and whose stress meets it a third time becomes a
# cohesionless granular point (stage 2) that carries only its compressive pressure, K tr(E) I for tr(E) < 0
# (the scratch patch of the issue: seed 4 of omega 5 then lost its capacity). Each stage is released
# linearly over release_time from its onset: S = g S_before + (1 - g) S_after, g = 1 - d_stage.
# The two cracks' stress is the rock's at the strain less both crack jumps, S = C : (E - sym(n1 (x) a1) -
# sym(n2 (x) a2)): an open crack's jump is free (no traction across it), a closed one's is its slip (stick, or
# slip capped at mu_r p_N). The jumps are found by block Gauss-Seidel, each crack in turn against the stress of
# the rock with the other's jump (crack_jump: the one-crack answer of crack_stress, exact for that block); for
# open cracks this is the minimum of the energy over both jumps, reached geometrically (TWO_CRACK_SWEEPS).
STAGE_ONE_CRACK = wp.constant(0)
STAGE_TWO_CRACKS = wp.constant(1)
STAGE_GRANULAR = wp.constant(2)
TWO_CRACK_SWEEPS = 12
# a second crack within this angle of the first is the first (its normal is turned away to it)
SECOND_CRACK_MIN_COS = 0.866


@wp.func
def jump_stress(n: wp.vec3, a: wp.vec3, lame_lambda: float, shear_modulus: float):
    """C : sym(n (x) a) [Pa]: the stress a crack jump a (a strain vector on the plane of normal n) takes out."""
    return (lame_lambda * wp.dot(n, a)) * wp.identity(n=3, dtype=float) + shear_modulus * (wp.outer(n, a)
                                                                                          + wp.outer(a, n))


@wp.func
def crack_jump(S_other: wp.mat33, n: wp.vec3, slip: wp.vec3, lame_lambda: float, shear_modulus: float,
               friction: float, cohesion: float, slide: int):
    """(a, slip_new, open) of one crack of normal n in rock at the stress S_other (the strain less the other
    cracks' jumps): open (t_n > 0), the free jump a = t_t / mu + t_n / (lambda + 2 mu) n that zeroes the traction
    (crack_stress's opening); closed, a = the slip, returned onto mu_r p_N + cohesion where slide != 0."""
    t = S_other * n
    tn = wp.dot(t, n)
    tt = t - tn * n
    if tn > 0.0:
        return tt / shear_modulus + (tn / (lame_lambda + 2.0 * shear_modulus)) * n, tt / shear_modulus, 1
    s = slip
    if slide != 0:
        tau = tt - shear_modulus * s
        size = wp.length(tau)
        cap = friction * (-tn) + cohesion
        if size > cap:
            s = s + ((size - cap) / (shear_modulus * size)) * tau
    return s, s, 0


@wp.func
def two_crack_stress(Sb: wp.mat33, E: wp.mat33, n1: wp.vec3, s1: wp.vec3, n2: wp.vec3, s2: wp.vec3,
                     lame_lambda: float, shear_modulus: float, friction: float, cohesion: float, slide: int):
    """(S, psi, s1_new, s2_new, open1, open2) of the rock with two complete cracks at the strain E (intact
    stress Sb), their slips s1, s2 held (slide = 0) or returned (slide = 1)."""
    a1 = s1
    a2 = s2
    s1n = s1
    s2n = s2
    o1 = int(0)
    o2 = int(0)
    for sweep in range(TWO_CRACK_SWEEPS):
        a1, s1n, o1 = crack_jump(Sb - jump_stress(n2, a2, lame_lambda, shear_modulus), n1, s1, lame_lambda,
                                 shear_modulus, friction, cohesion, slide)
        a2, s2n, o2 = crack_jump(Sb - jump_stress(n1, a1, lame_lambda, shear_modulus), n2, s2, lame_lambda,
                                 shear_modulus, friction, cohesion, slide)
    S = Sb - jump_stress(n1, a1, lame_lambda, shear_modulus) - jump_stress(n2, a2, lame_lambda, shear_modulus)
    jump = 0.5 * (wp.outer(n1, a1) + wp.outer(a1, n1) + wp.outer(n2, a2) + wp.outer(a2, n2))
    return S, 0.5 * wp.ddot(S, E - jump), s1n, s2n, o1, o2


@wp.func
def granular_stress(E: wp.mat33, lame_lambda: float, shear_modulus: float):
    """(S, psi) of a cohesionless granular point: its compressive pressure only, K tr(E) I for tr(E) < 0."""
    tr = wp.min(wp.trace(E), 0.0)
    bulk = lame_lambda + 2.0 / 3.0 * shear_modulus
    return (bulk * tr) * wp.identity(n=3, dtype=float), 0.5 * bulk * tr * tr


@wp.func
def stage_ends(stage: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, n1: wp.vec3, slip1: wp.vec3, n2: wp.vec3,
               slip1b: wp.vec3, slip2: wp.vec3, lame_lambda: float, shear_modulus: float, friction: float,
               cohesion: float, slide: int):
    """(S_leave, psi_leave, S_onto, psi_onto, slip1, slip1b, slip2, open1, open2) of a particle past its first
    crack: the state its stage releases from (stage 1: the complete first crack alone, its slip slip1; stage 2:
    both cracks) and the one it releases onto (stage 1: both cracks, crack 1's slip beside crack 2 slip1b;
    stage 2: the granular point)."""
    S2, psi2, s1b, s2, o1b, o2 = two_crack_stress(Sb, E, n1, slip1b, n2, slip2, lame_lambda, shear_modulus,
                                                  friction, cohesion, slide)
    if stage == STAGE_TWO_CRACKS:
        S1, psi1, s1, o1 = crack_stress(Sb, psi_b, n1, slip1, lame_lambda, shear_modulus, friction, cohesion, slide)
        return S1, psi1, S2, psi2, s1, s1b, s2, o1b, o2
    Sg, psig = granular_stress(E, lame_lambda, shear_modulus)
    return S2, psi2, Sg, psig, slip1, s1b, s2, o1b, o2


@wp.func
def staged_stress(stage: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, g1: float, g_stage: float, n1: wp.vec3,
                  slip1: wp.vec3, n2: wp.vec3, slip1b: wp.vec3, slip2: wp.vec3, lame_lambda: float,
                  shear_modulus: float, friction: float, cohesion: float, slide: int):
    """(S, psi, slip1, slip1b, slip2, open1, open2) of a cracked particle at its stage: one crack (the split g1
    S_b + (1 - g1) S_c), else g_stage between the two ends of its stage (stage_ends)."""
    if stage == STAGE_ONE_CRACK:
        S, psi, s, o = fault_stress(Sb, psi_b, g1, n1, slip1, lame_lambda, shear_modulus, friction, cohesion, slide)
        return S, psi, s, slip1b, slip2, o, 0
    SL, psiL, SO, psiO, s1, s1b, s2, o1, o2 = stage_ends(stage, Sb, psi_b, E, n1, slip1, n2, slip1b, slip2,
                                                         lame_lambda, shear_modulus, friction, cohesion, slide)
    return g_stage * SL + (1.0 - g_stage) * SO, g_stage * psiL + (1.0 - g_stage) * psiO, s1, s1b, s2, o1, o2


@wp.func
def stage_levels(stage: int, g_first: float, stage_damage: float):
    """(g1, g_stage) staged_stress is evaluated at: one crack, its degradation g_first and 1; from the second
    stage on, the first crack complete (0) and the stage's 1 - its release (fault_stage_damage)."""
    if stage == STAGE_ONE_CRACK:
        return g_first, 1.0
    return 0.0, 1.0 - stage_damage


@wp.func
def stage_release(g_old: float, g_scheduled: float, psi_leave: float, psi_onto: float):
    """The stage's g this step: the scheduled release, min(g_old, g_scheduled), where the state it releases onto
    holds no more energy than the one it leaves at this strain and these slips (stage_ends), else g_old (held
    until it would free energy). psi is linear in g between the two, so the release never raises the energy."""
    if psi_onto > psi_leave:
        return g_old
    return wp.min(g_old, g_scheduled)


@wp.func
def release_damage(time: float, onset_time: float, release_time: float):
    """Route (a): d rising linearly from 0 at onset to 1 after release_time [s]."""
    if release_time <= 0.0:
        return 1.0
    return wp.clamp((time - onset_time) / release_time, 0.0, 1.0)


# Wu's linear-softening shape parameter p of the cohesive degradation, and the Jacobi sweeps a step
COHESIVE_SHAPE = -0.5
JACOBI_SWEEPS = 3
# the degradation's factor M = 2 G / (pi l Y0) where Y0 is this small: no crack has none
MIN_THRESHOLD = 1.0e-3


@wp.func
def cohesive_degradation(d: float, M: float):
    """Wu's g(d) = (1 - d)^2 / ((1 - d)^2 + M d (1 + p d)), p = COHESIVE_SHAPE; M < 0 marks route (a): 1 - d."""
    if M < 0.0:
        return 1.0 - d
    a = (1.0 - d) * (1.0 - d)
    return a / (a + M * d * (1.0 + COHESIVE_SHAPE * d))


@wp.func
def cohesive_slope(d: float, M: float):
    """-g'(d) of cohesive_degradation (>= 0)."""
    a = (1.0 - d) * (1.0 - d)
    b = M * d * (1.0 + COHESIVE_SHAPE * d)
    da = -2.0 * (1.0 - d)
    db = M * (1.0 + 2.0 * COHESIVE_SHAPE * d)
    den = a + b
    return -(da * den - a * (da + db)) / (den * den)


@wp.func
def degradation_factor(threshold: float, fracture_energy: float, length: float):
    """M = 2 G / (pi l Y0) of a crack with onset driving force Y0 [J/m^3] (route (b))."""
    return 2.0 * fracture_energy / (wp.pi * length * wp.max(threshold, MIN_THRESHOLD))


# the crack band (release = band): a tensile crack's traction falls linearly with its opening w from its
# strength f at w = 0 to nothing at w_c = 2 G_I / f, the opening smeared over a band of width
# BAND_WIDTH_RATIO dx (the particle: Bazant and Oh 1983), so that each cracked particle dissipates G_I per
# crack area dx^2 whatever dx is (docs/fracture.md "The crack band")
BAND_WIDTH_RATIO = 1.0


@wp.func
def band_opening_traction(strength: float, fracture_energy: float, modulus: float, width: float):
    """T_c [Pa]: the crack-normal traction of the uncracked rock at which the band's crack has opened w_c =
    2 G / f (its traction gone). modulus is the rock's P-wave modulus lambda + 2 mu (the band is held
    laterally by its neighbours); never below the strength (a band wider than 2 E G / f^2 would snap back)."""
    w_c = 2.0 * fracture_energy / strength
    return wp.max(modulus * w_c / width, 1.0001 * strength)


@wp.func
def band_damage(peak_traction: float, strength: float, critical_traction: float):
    """d of a band crack from the largest crack-normal traction T [Pa] its uncracked rock has read: the
    crack's traction t = g T with g = 1 - d follows t = f (1 - w / w_c) with w = width (T - t) / modulus,
    so t = f (T_c - T) / (T_c - f) between T = f (d = 0) and T = T_c (d = 1). d never falls as T falls
    (the crack unloads along its secant)."""
    if peak_traction <= strength:
        return 0.0
    if peak_traction >= critical_traction:
        return 1.0
    t = strength * (critical_traction - peak_traction) / (critical_traction - strength)
    return 1.0 - t / peak_traction


@wp.kernel
def solve_cohesive_damage(
    particle_offset: int,
    reference_position: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    damage_code: wp.array[wp.int32],
    driving: wp.array[float],
    threshold: wp.array[float],
    damage_floor: wp.array[float],
    damage_in: wp.array[float],
    fracture_energy: float,
    shear_fracture_energy: float,
    length: float,
    max_increment: float,
    # outputs
    damage_out: wp.array[float],
):
    """One Jacobi sweep of the cohesive phase-field equation (module docstring) from damage_in: each cracked
    particle's d in [floor, floor + max_increment] (and <= 1) with its neighbours' d held; 0 without a crack."""
    i = wp.tid() + particle_offset
    code = damage_code[i]
    if code == 0:
        damage_out[i] = 0.0
        return
    Xi = reference_position[i]
    l2 = length * length
    K = float(0.0)
    B = float(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        X_ij = Xi - reference_position[j]
        c = -2.0 * wp.dot(X_ij, pair_gradient[k]) / wp.dot(X_ij, X_ij) * l2
        K += c
        B += c * damage_in[j]
    G = shear_fracture_energy
    if code == 1:
        G = fracture_energy
    M = degradation_factor(threshold[i], G, length)
    # R(d) - LHS(d) with R = -g'(d) H / A, A = G / (pi l), LHS = 2 (1 - B) + 2 d (K - 1)
    scale = driving[i] * wp.pi * length / G
    lo = damage_floor[i]
    hi = wp.min(1.0, lo + max_increment)
    f_lo = cohesive_slope(lo, M) * scale - 2.0 * (1.0 - B) - 2.0 * lo * (K - 1.0)
    if f_lo <= 0.0:
        damage_out[i] = lo
        return
    f_hi = cohesive_slope(hi, M) * scale - 2.0 * (1.0 - B) - 2.0 * hi * (K - 1.0)
    if f_hi >= 0.0:
        damage_out[i] = hi
        return
    for it in range(24):
        mid = 0.5 * (lo + hi)
        f_mid = cohesive_slope(mid, M) * scale - 2.0 * (1.0 - B) - 2.0 * mid * (K - 1.0)
        if f_mid > 0.0:
            lo = mid
        else:
            hi = mid
    damage_out[i] = 0.5 * (lo + hi)


def launch_cohesive_damage(model, solver, state, law, dt):
    """JACOBI_SWEEPS sweeps from the law's damage (also the floor), the new damage left in law.fault_damage and
    the last step's in law.fault_damage_previous (the stress pass books the energy between them)."""
    mat = model.material
    wp.copy(law.fault_damage_previous, law.fault_damage)
    launch_sweeps(solve_cohesive_damage, model, solver.threads,
                  before=[model.particle_reference_position, model.neighbour_offsets, model.neighbour_indices,
                          model.pair_gradient, state.particle_damage, law.fault_driving, law.fault_threshold,
                          law.fault_damage_previous],
                  after=[mat.fracture_energy, mat.shear_fracture_energy, law.phase_length,
                         float(dt / law.release_time) if law.release_time > 0.0 else 1.0],
                  solution=law.fault_damage, scratch=law.fault_damage_scratch, sweeps=JACOBI_SWEEPS)


@wp.kernel
def compute_stress_fault(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_broken: wp.array[wp.uint8],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    particle_sigma_c: wp.array[float],
    particle_breakable: wp.array[wp.int32],
    displacement: wp.array[wp.vec3],
    interaction: wp.array[float],
    damage_in: wp.array[wp.int32],
    damage_time_in: wp.array[float],
    damage_dissipation_in: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    friction: float,
    plane_angle: float,
    tensile_ratio: float,
    mode_rule: int,
    release_time: float,
    reference_position: wp.array[wp.vec3],
    dx: float,
    obscure: int,
    obscured: wp.array[float],
    cohesive: int,
    band: int,
    fracture_energy: float,
    shear_fracture_energy: float,
    length: float,
    damage_previous: wp.array[float],
    cut: int,
    residual_strength: float,
    max_cracks: int,
    last_stage: int,
    stepping: int,
    time: float,
    release_open: int,
    energy_before: wp.array[float],
    reform_in: wp.array[float],
    reform_cap: int,
    strain_offset: wp.array[wp.mat33],
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    damage_dissipation_out: wp.array[float],
    fault_normal: wp.array[wp.vec3],
    fault_slip: wp.array[wp.vec3],
    fault_damage: wp.array[float],
    fault_open: wp.array[wp.int32],
    friction_work: wp.array[float],
    last_strain: wp.array[wp.mat33],
    driving: wp.array[float],
    threshold: wp.array[float],
    peak_shear: wp.array[float],
    particle_dirty: wp.array[wp.int32],
    damage_counter: wp.array[wp.int32],
    fault_stage: wp.array[wp.int32],
    fault_stage_time: wp.array[float],
    fault_stage_damage: wp.array[float],
    fault_normal2: wp.array[wp.vec3],
    fault_slip1b: wp.array[wp.vec3],
    fault_slip2: wp.array[wp.vec3],
    fault_open2: wp.array[wp.int32],
    released: wp.array[wp.int32],
    reform_out: wp.array[float],
    release_count: wp.array[wp.int32],
    particle_cuts: wp.array[wp.int32],
):
    """Stress of the fault law (module docstring): intact particles elastic with the Hoek-Brown check on
    their stress; cracked ones the split on their plane, the slip returned and d released at this step's
    time (stepping = 1) or held (stepping = 0: forces at a given state, the slip returned at fixed strain,
    nothing released). Each particle reads and writes only its own crack state; the neighbours' normals are
    read for a new crack's plane only where their cracks are older than this step (damage_in)."""
    i = wp.tid() + particle_offset
    d_code = damage_in[i]
    t_fail = damage_time_in[i]
    h = bonded_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, displacement,
                            interaction, cut)
    L = particle_correction[i]
    grad_u = h * L
    F = wp.identity(n=3, dtype=float) + grad_u
    deformation_gradient[i] = F
    E, Sb = strain_and_stress(grad_u, lame_lambda, shear_modulus)
    if reform_cap != 0:
        # the strain the law reads: less the jumps of the re-forms capped so far (reform_energy)
        E = E - strain_offset[i]
        Sb = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    psi_b = 0.5 * wp.ddot(Sb, E)
    E_last = E
    if stepping != 0:
        E_last = last_strain[i]
    last_strain[i] = E
    V = particle_volume[i]
    dissipated = damage_dissipation_in[i]
    if release_open != 0:
        reform_out[i] = reform_in[i]
        if released[i] != 0:
            # released (option release_open): traction free and out of every sum, as the particle law's
            damage_out[i] = d_code
            damage_time_out[i] = t_fail
            damage_dissipation_out[i] = dissipated
            stress[i] = wp.mat33(0.0)
            pk1_corrected[i] = wp.mat33(0.0)
            strain_energy[i] = 0.0
            return
    # the energy at this strain and the last step's crack state: what a re-formed correction is booked against
    psi_reference = psi_b
    if d_code == 0 and particle_breakable[i] != 0:
        if failure_mode(cauchy_stress(F, Sb), particle_sigma_c[i], hb_m, hb_s) != 0:
            mode = int(0)
            n = wp.vec3(0.0)
            if obscure != 0 and obscured[i] <= time:
                # inside a crack's zone: only a continuation of a neighbour's crack in its plane
                mode, n = continued_plane(i, dx, reference_position, neighbour_offsets, neighbour_indices,
                                          damage_in, fault_normal)
            else:
                mode, n = fault_plane(i, Sb, plane_angle, tensile_ratio * particle_sigma_c[i], mode_rule,
                                      neighbour_offsets, neighbour_indices, damage_in, fault_normal)
            if mode != 0:
                d_code = mode
                t_fail = time
                fault_normal[i] = n
                fault_slip[i] = wp.vec3(0.0)
                fault_damage[i] = 0.0
                wp.atomic_add(damage_counter, 0, 1)
                # the shear the plane carried as it failed (a residual cohesion's scale)
                t_on = Sb * n
                peak_shear[i] = wp.length(t_on - wp.dot(t_on, n) * n)
                if cohesive != 0:
                    # the driving force at onset: where the cohesive equation starts (module docstring)
                    t0 = Sb * n
                    tn0 = wp.dot(t0, n)
                    y0 = 0.5 * wp.max(tn0, 0.0) * wp.max(tn0, 0.0) / (lame_lambda + 2.0 * shear_modulus)
                    if mode == 2:
                        excess = wp.length(t0 - tn0 * n) - friction * wp.max(-tn0, 0.0)
                        y0 = 0.5 * excess * excess / shear_modulus
                    threshold[i] = wp.max(y0, MIN_THRESHOLD)
                    driving[i] = threshold[i]
                if band != 0 and mode == FAULT_TENSILE:
                    # the band's strength: the crack-normal tension it failed at, never below the particle's
                    # tensile strength; and the largest crack-normal tension read so far
                    tn0 = wp.dot(Sb * n, n)
                    threshold[i] = wp.max(tn0, tensile_ratio * particle_sigma_c[i])
                    driving[i] = tn0
                    # from its onset the band crack cuts its neighbours' pairs across it (re-formed at the
                    # step's end, FaultLaw.end_step): they read its displacement, not the opening across it
                    particle_cuts[i] = 1
                    particle_dirty[i] = 1
                    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
                        particle_dirty[neighbour_indices[k]] = 1
                    wp.atomic_add(release_count, 0, 1)
                if obscure != 0:
                    obscured[i] = wp.min(obscured[i], time)
    damage_out[i] = d_code
    damage_time_out[i] = t_fail
    S = Sb
    psi = psi_b
    if d_code != 0:
        n = fault_normal[i]
        d_old = fault_damage[i]
        M = float(-1.0)
        if cohesive != 0:
            d_old = damage_previous[i]
            G = shear_fracture_energy
            if d_code == 1:
                G = fracture_energy
            M = degradation_factor(threshold[i], G, length)
        g_old = cohesive_degradation(d_old, M)
        slip_old = fault_slip[i]
        stage = fault_stage[i]
        n2 = fault_normal2[i]
        slip1b_old = fault_slip1b[i]
        slip2_old = fault_slip2[i]
        gs_new = float(1.0)
        g_old, gs_old = stage_levels(stage, g_old, fault_stage_damage[i])
        # friction: the slips returned at the old d
        cohesion = residual_strength * peak_shear[i]
        S1, psi1, h1, h1b, h2, o1, p1 = staged_stress(stage, Sb, psi_b, E, g_old, gs_old, n, slip_old, n2,
                                                      slip1b_old, slip2_old, lame_lambda, shear_modulus, friction,
                                                      cohesion, 0)
        S2, psi2, s_new, s1b_new, s2_new, is_open, open2 = staged_stress(
            stage, Sb, psi_b, E, g_old, gs_old, n, slip_old, n2, slip1b_old, slip2_old, lame_lambda, shear_modulus,
            friction, cohesion, 1)
        psi_reference = psi1
        friction_work[i] = friction_work[i] + (psi1 - psi2 - 0.5 * wp.ddot(S1 - S2, E - E_last)) * V
        # damage: the new d at the new slip (route (b): solved before this pass, in fault_damage)
        d_new = d_old
        if cohesive != 0:
            d_new = fault_damage[i]
        elif stepping != 0:
            if band != 0 and d_code == FAULT_TENSILE:
                # the crack band: d from the largest crack-normal tension of the uncracked rock (band_damage)
                driving[i] = wp.max(driving[i], wp.dot(Sb * n, n))
                f = threshold[i]
                t_c = band_opening_traction(f, fracture_energy, lame_lambda + 2.0 * shear_modulus,
                                            BAND_WIDTH_RATIO * dx)
                d_new = wp.max(d_old, band_damage(driving[i], f, t_c))
            else:
                d_new = wp.max(d_old, release_damage(time, t_fail, release_time))
        g_new = cohesive_degradation(d_new, M)
        S3 = Sb
        psi3 = psi_b
        if stage == STAGE_ONE_CRACK:
            S3, psi3, h3, h3b, h4, o3, p3 = staged_stress(stage, Sb, psi_b, E, g_new, 1.0, n, s_new, n2, s1b_new,
                                                          s2_new, lame_lambda, shear_modulus, friction, cohesion, 0)
        else:
            # the stage's release at the new slips: its two ends once, g between them
            SL, psiL, SO, psiO, h3, h3b, h4, o3, p3 = stage_ends(stage, Sb, psi_b, E, n, s_new, n2, s1b_new, s2_new,
                                                                 lame_lambda, shear_modulus, friction, cohesion, 0)
            gs_new = gs_old
            if stepping != 0:
                gs_new = stage_release(gs_old, 1.0 - release_damage(time, fault_stage_time[i], release_time), psiL,
                                       psiO)
            fault_stage_damage[i] = 1.0 - gs_new
            S3 = gs_new * SL + (1.0 - gs_new) * SO
            psi3 = gs_new * psiL + (1.0 - gs_new) * psiO
        if cohesive != 0 and stepping != 0 and stage == STAGE_ONE_CRACK:
            # the driving force for the next step's damage: the crack-normal tension (mode I), the slip work
            # beyond friction on the plane (mode II)
            t = Sb * n
            tn = wp.dot(t, n)
            if d_code == 1:
                driving[i] = wp.max(driving[i], 0.5 * wp.max(tn, 0.0) * wp.max(tn, 0.0)
                                    / (lame_lambda + 2.0 * shear_modulus))
            else:
                dE = E - E_last
                dgamma = 2.0 * (dE * n - wp.dot(n, dE * n) * n)
                excess = wp.length(t - tn * n) - friction * wp.max(-tn, 0.0)
                driving[i] = driving[i] + wp.max(excess, 0.0) * wp.length(dgamma)
        dissipated += (psi2 - psi3 - 0.5 * wp.ddot(S2 - S3, E - E_last)) * V
        fault_slip[i] = s_new
        fault_slip1b[i] = s1b_new
        fault_slip2[i] = s2_new
        fault_open2[i] = open2
        fault_damage[i] = d_new
        if cut == 2 and d_old < CRACK_COMPLETE and d_new >= CRACK_COMPLETE:
            # the crack completes: the neighbours' pairs over it are cut at the next step
            particle_dirty[i] = 1
            for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
                particle_dirty[neighbour_indices[k]] = 1
        fault_open[i] = is_open
        S = S3
        psi = psi3
        if release_open != 0 and stepping != 0 and d_code == FAULT_TENSILE and stage == STAGE_ONE_CRACK:
            if d_new >= 1.0 and is_open != 0:
                # a complete open tensile crack is a free surface: the particle is released, its stress along
                # the plane dissipated, and from the next step it leaves every sum (the neighbours' pairs
                # across it cut and their corrections re-formed, kernels/correction.py)
                released[i] = 1
                wp.atomic_add(release_count, 0, 1)
                dissipated += (psi3 - 0.5 * wp.ddot(S3, E - E_last)) * V
                S = wp.mat33(0.0)
                psi = 0.0
                particle_dirty[i] = 1
                for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
                    particle_dirty[neighbour_indices[k]] = 1
        # the next failure (from the next step on): a complete stage whose stress meets the criterion again
        # (not a crack released in this pass: it is a free surface from now on)
        just_released = int(0)
        if release_open != 0:
            just_released = released[i]
        if stepping != 0 and max_cracks >= 2 and stage < last_stage and just_released == 0:
            complete = gs_new <= 0.0
            if stage == STAGE_ONE_CRACK:
                complete = d_new >= 1.0 or (cohesive != 0 and d_new >= CRACK_COMPLETE)
            if complete and failure_mode(cauchy_stress(F, S3), particle_sigma_c[i], hb_m, hb_s) != 0:
                fault_stage[i] = stage + 1
                fault_stage_time[i] = time
                fault_stage_damage[i] = 0.0
                if stage == STAGE_ONE_CRACK:
                    m2, n_new = fault_plane(i, S3, plane_angle, tensile_ratio * particle_sigma_c[i], mode_rule,
                                            neighbour_offsets, neighbour_indices, damage_in, fault_normal)
                    c = wp.dot(n_new, n)
                    if wp.abs(c) > SECOND_CRACK_MIN_COS:
                        # the same plane: the second crack is the one across the first
                        n_new = n_new - c * n
                        if wp.length(n_new) < 1.0e-3:
                            n_new = wp.cross(n, wp.vec3(0.0, 0.0, 1.0))
                            if wp.length(n_new) < 1.0e-3:
                                n_new = wp.cross(n, wp.vec3(1.0, 0.0, 0.0))
                        n_new = wp.normalize(n_new)
                    fault_normal2[i] = n_new
                    fault_slip1b[i] = s_new
                    fault_slip2[i] = wp.vec3(0.0)
    if release_open != 0 and energy_before[i] >= 0.0:
        # the correction was re-formed (a neighbour released, FaultLaw.end_step): the change at fixed displacement
        reform_out[i] = reform_out[i] + psi_reference * V - energy_before[i]
    damage_dissipation_out[i] = dissipated
    stress[i] = cauchy_stress(F, S)
    pk1_corrected[i] = F * S * L
    strain_energy[i] = psi * V


def launch_stress_fault(model, solver, law, state_in, state_out, time, stepping=True):
    mat = model.material
    launch_split(
        compute_stress_fault,
        model,
        solver.threads,
        inputs=[*kept_law_inputs(model, solver, state_in, state_out), mat.shear_modulus, mat.hb_m, mat.hb_s,
                law.friction, law.plane_angle, mat.tensile_strength_ratio, MODE_RULES.index(law.mode_rule),
                law.release_time, model.particle_reference_position, model.dx,
                int(law.obscuration_speed > 0.0), law.fault_obscured, int(law.cohesive), int(law.band),
                mat.fracture_energy,
                mat.shear_fracture_energy, law.phase_length, law.fault_damage_previous,
                2 if law.cut_over_cracks else int(law.discrete_bands or law.release_open),
                law.residual_strength, int(law.max_cracks),
                int(STAGE_GRANULAR) if law.granular else int(STAGE_TWO_CRACKS), int(stepping), float(time),
                int(law.release_open), law.energy_before_reform, state_in.particle_reform_energy,
                int(law.reform_cap), law.fault_strain_offset],
        outputs=[*kept_law_outputs(solver, state_out), law.fault_normal, law.fault_slip, law.fault_damage,
                 law.fault_open, law.friction_work, law.fault_last_strain, law.fault_driving, law.fault_threshold,
                 law.fault_peak_shear, solver.particle_dirty, solver.damage_counter, law.fault_stage,
                 law.fault_stage_time, law.fault_stage_damage, law.fault_normal2, law.fault_slip1b, law.fault_slip2,
                 law.fault_open2, law.fault_released, state_out.particle_reform_energy, law.release_count,
                 solver.particle_cuts],
    )


@wp.func
def reform_energy_density(i: int, h: wp.mat33, L: wp.mat33, cap: int, strain_offset: wp.array[wp.mat33],
                          damage: wp.array[wp.int32], fault_damage: wp.array[float], fault_normal: wp.array[wp.vec3],
                          fault_slip: wp.array[wp.vec3], fault_stage: wp.array[wp.int32],
                          fault_stage_damage: wp.array[float], fault_normal2: wp.array[wp.vec3],
                          fault_slip1b: wp.array[wp.vec3], fault_slip2: wp.array[wp.vec3], peak_shear: wp.array[float],
                          lame_lambda: float, shear_modulus: float, friction: float, residual_strength: float):
    """(E, psi) of particle i with the bonded gradient sum h and correction L: the strain its stress reads
    (less its offset under reform_cap) and the energy density of its last crack state there, before the slip
    return and the release (what compute_stress_fault books a re-form against, its psi_reference)."""
    E, Sb = strain_and_stress(h * L, lame_lambda, shear_modulus)
    if cap != 0:
        E = E - strain_offset[i]
        Sb = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    psi = 0.5 * wp.ddot(Sb, E)
    if damage[i] != 0:
        stage = fault_stage[i]
        g1, gs = stage_levels(stage, 1.0 - fault_damage[i], fault_stage_damage[i])
        S1, psi1, h1, h1b, h2, o1, p1 = staged_stress(stage, Sb, psi, E, g1, gs, fault_normal[i], fault_slip[i],
                                                      fault_normal2[i], fault_slip1b[i], fault_slip2[i], lame_lambda,
                                                      shear_modulus, friction, residual_strength * peak_shear[i], 0)
        psi = psi1
    return E, psi


@wp.kernel
def reform_energy(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_broken: wp.array[wp.uint8],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    displacement: wp.array[wp.vec3],
    interaction: wp.array[float],
    particle_dirty: wp.array[wp.int32],
    damage: wp.array[wp.int32],
    released: wp.array[wp.int32],
    fault_damage: wp.array[float],
    fault_normal: wp.array[wp.vec3],
    fault_slip: wp.array[wp.vec3],
    fault_stage: wp.array[wp.int32],
    fault_stage_damage: wp.array[float],
    fault_normal2: wp.array[wp.vec3],
    fault_slip1b: wp.array[wp.vec3],
    fault_slip2: wp.array[wp.vec3],
    peak_shear: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    friction: float,
    residual_strength: float,
    cap: int,
    after: int,
    # outputs (before: energy and strain_before; after: strain_offset)
    strain_offset: wp.array[wp.mat33],
    energy: wp.array[float],
    strain_before: wp.array[wp.mat33],
):
    """Option release_open, around a re-form, at the state's displacement and the last crack state.
    Before it (after = 0): V psi of each particle whose correction is about to be re-formed, with the last
    step's pairs, interaction factors and correction (the stress pass's psi before its slip return and
    release), -1 elsewhere; compute_stress_fault books the difference to the re-formed value as re-forming
    energy (as kernels/damage.py does for the particle law); under reform_cap also the strain it reads.
    After it (after = 1, reform_cap): a particle whose re-formed correction would raise its energy keeps the
    strain it read before, its offset taking the jump (module docstring)."""
    i = wp.tid() + particle_offset
    if after == 0:
        energy[i] = -1.0
        if particle_dirty[i] == 0 or released[i] != 0:
            return
    elif energy[i] < 0.0:
        return
    if interaction[i] <= 0.0:
        return
    h = bonded_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, displacement,
                            interaction, 1)
    E, psi = reform_energy_density(i, h, particle_correction[i], cap, strain_offset, damage, fault_damage,
                                   fault_normal, fault_slip, fault_stage, fault_stage_damage, fault_normal2,
                                   fault_slip1b, fault_slip2, peak_shear, lame_lambda, shear_modulus, friction,
                                   residual_strength)
    if after == 0:
        energy[i] = psi * particle_volume[i]
        if cap != 0:
            strain_before[i] = E
    elif psi * particle_volume[i] > energy[i]:
        strain_offset[i] = strain_offset[i] + (E - strain_before[i])


@wp.kernel
def add_forces_scaled(part: wp.array[wp.vec3], scale: float, force: wp.array[wp.vec3]):
    """force += scale part: the continuum's forces taken out (-1) and put back re-evaluated (+1), the
    others (contacts, bar ends) kept."""
    i = wp.tid()
    force[i] = force[i] + scale * part[i]


@wp.kernel
def apply_releases(released: wp.array[wp.int32], interaction: wp.array[float]):
    """Option release_open: the released particles' interaction factor 0 (out of every sum), the others' 1."""
    i = wp.tid()
    interaction[i] = wp.where(released[i] != 0, 0.0, 1.0)


def launch_reform_energy(model, solver, law, state_in, state_out, after: bool):
    """reform_energy before (after = False) or after the re-form, at state_out's displacement, the crack state
    of state_in's damage codes."""
    launch_split(
        reform_energy,
        model,
        solver.threads,
        inputs=[model.neighbour_offsets, model.neighbour_indices, model.pair_gradient, solver.pair_broken,
                model.particle_volume, solver.particle_correction, state_out.particle_displacement,
                solver.particle_interaction, solver.particle_dirty, state_in.particle_damage, law.fault_released,
                law.fault_damage, law.fault_normal, law.fault_slip, law.fault_stage, law.fault_stage_damage,
                law.fault_normal2, law.fault_slip1b, law.fault_slip2, law.fault_peak_shear,
                model.material.lame_lambda, model.material.shear_modulus, law.friction, law.residual_strength,
                int(law.reform_cap), int(after)],
        outputs=[law.fault_strain_offset, law.energy_before_reform, law.strain_before_reform],
    )


def launch_releases(model, solver, law, state_in, state_out):
    """Option release_open, at a step's start: the energy of the particles about to be re-formed, then the
    releases of the last step into the interaction factors (kernels/correction.py re-forms after)."""
    launch_reform_energy(model, solver, law, state_in, state_out, after=False)
    wp.launch(apply_releases, dim=model.particle_count, inputs=[law.fault_released],
              outputs=[solver.particle_interaction], device=model.device)


@wp.kernel
def evaluate_fault_stress(
    strain: wp.array[wp.mat33],
    normal: wp.array[wp.vec3],
    slip: wp.array[wp.vec3],
    g: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    friction: float,
    cohesion: float,
    slide: int,
    # outputs
    stress: wp.array[wp.mat33],
    energy: wp.array[float],
    slip_out: wp.array[wp.vec3],
    open_out: wp.array[wp.int32],
):
    """fault_stress over arrays of states (used by tests): PK2 stress [Pa] and energy density [J/m^3]."""
    i = wp.tid()
    E = strain[i]
    Sb = lame_lambda * wp.trace(E) * wp.identity(n=3, dtype=float) + 2.0 * shear_modulus * E
    S, psi, s, o = fault_stress(Sb, 0.5 * wp.ddot(Sb, E), g[i], normal[i], slip[i], lame_lambda, shear_modulus,
                                friction, cohesion, slide)
    stress[i] = S
    energy[i] = psi
    slip_out[i] = s
    open_out[i] = o


@wp.kernel
def evaluate_staged_stress(
    strain: wp.array[wp.mat33],
    stage: int,
    g_stage: wp.array[float],
    n1: wp.array[wp.vec3],
    slip1: wp.array[wp.vec3],
    n2: wp.array[wp.vec3],
    slip1b: wp.array[wp.vec3],
    slip2: wp.array[wp.vec3],
    lame_lambda: float,
    shear_modulus: float,
    friction: float,
    slide: int,
    # outputs
    stress: wp.array[wp.mat33],
    energy: wp.array[float],
    slip1b_out: wp.array[wp.vec3],
    slip2_out: wp.array[wp.vec3],
    open1_out: wp.array[wp.int32],
    open2_out: wp.array[wp.int32],
):
    """staged_stress of a particle past its first crack (stage 1 or 2, the first crack complete) over arrays of
    states (used by tests): PK2 stress [Pa], energy density [J/m^3], the two-crack slips and openings."""
    i = wp.tid()
    E = strain[i]
    Sb = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    S, psi, s1, s1b, s2, o1, o2 = staged_stress(stage, Sb, 0.5 * wp.ddot(Sb, E), E, 0.0, g_stage[i], n1[i], slip1[i],
                                                n2[i], slip1b[i], slip2[i], lame_lambda, shear_modulus, friction,
                                                0.0, slide)
    stress[i] = S
    energy[i] = psi
    slip1b_out[i] = s1b
    slip2_out[i] = s2
    open1_out[i] = o1
    open2_out[i] = o2


@wp.kernel
def evaluate_band_damage(
    peak_traction: wp.array[float],
    strength: float,
    fracture_energy: float,
    modulus: float,
    width: float,
    # outputs
    damage: wp.array[float],
):
    """band_damage over an array of largest crack-normal tensions [Pa] (used by tests)."""
    i = wp.tid()
    damage[i] = band_damage(peak_traction[i], strength,
                            band_opening_traction(strength, fracture_energy, modulus, width))


@wp.kernel
def evaluate_stage_release(
    strain: wp.array[wp.mat33],
    stage: int,
    g_old: wp.array[float],
    g_scheduled: float,
    n1: wp.array[wp.vec3],
    slip1: wp.array[wp.vec3],
    n2: wp.array[wp.vec3],
    slip1b: wp.array[wp.vec3],
    slip2: wp.array[wp.vec3],
    lame_lambda: float,
    shear_modulus: float,
    friction: float,
    # outputs
    g_new: wp.array[float],
):
    """stage_release over arrays of states (used by tests)."""
    i = wp.tid()
    E = strain[i]
    Sb = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    SL, psiL, SO, psiO, s1, s1b, s2, o1, o2 = stage_ends(stage, Sb, 0.5 * wp.ddot(Sb, E), E, n1[i], slip1[i], n2[i],
                                                         slip1b[i], slip2[i], lame_lambda, shear_modulus, friction,
                                                         0.0, 0)
    g_new[i] = stage_release(g_old[i], g_scheduled, psiL, psiO)


@wp.kernel
def evaluate_fault_plane(
    stress: wp.array[wp.mat33],
    plane_angle: float,
    tensile_strength: float,
    mode_rule: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    damage: wp.array[wp.int32],
    normal_in: wp.array[wp.vec3],
    # outputs
    mode: wp.array[wp.int32],
    normal: wp.array[wp.vec3],
):
    """fault_plane over an array of stress states with no damaged neighbours (used by tests)."""
    i = wp.tid()
    m, n = fault_plane(i, stress[i], plane_angle, tensile_strength, mode_rule, neighbour_offsets, neighbour_indices,
                       damage, normal_in)
    mode[i] = m
    normal[i] = n


# Discrete bands (option discrete_bands; the last step, after the discontinuous SPH of Xia et al.
# 2025): a pair whose two ends are both complete cracks (d >= CRACK_COMPLETE) is taken out of the
# continuum for good (pair_broken = BAND_PAIR; the correction re-formed over the pairs left) and becomes a
# frictional contact between its two particles:
#     normal:     f_n = k g e,  g = r_0 - |x_ij| > 0 (closer than when the pair was cut: r_0, so that the contact
#                 starts unloaded and the cut creates no energy), e = x_ij / |x_ij|,
#     tangential: an elastic spring s (the relative tangential displacement since the pair closed, advanced
#                 by (v_i - v_j) dt, the drift's own increment), f_t = -k s, capped at mu_r f_n (Coulomb),
#     separated (g <= 0): no force, the spring reset.
# k = c V_i V_j / |X_ij|, c = 18 K / (pi delta^4) bond-based peridynamics' micromodulus (Silling 2000, delta
# the support radius): a neighbourhood of such pairs carries the rock's bulk modulus in compression, so a
# closed band is as stiff across as the rock it replaced. Each particle gathers over its own band pairs and
# writes its own force, spring and energies (the pair's two entries evolve as mirror images); it books half
# the pair's spring energy (`band_energy`, the ledger's `band_contact_energy`) and half its friction work
# (into friction_work, the ledger's friction_dissipation).
# The cut changes the strain the continuum reads at i (the pairs left, the intact L): `cut_band_pairs`
# books the jump of i's strain energy at the step's displacement as re-forming energy (the ledger's
# reform_energy, as for the particle law's re-formed corrections) and gives the stress kernel the last
# step's strain over the pairs left, so that its friction and damage booking sees no jump.
BAND_PAIR = wp.constant(wp.uint8(2))


@wp.func
def band_energy_density(h: wp.mat33, L: wp.mat33, lame_lambda: float, shear_modulus: float, g: float, n: wp.vec3,
                        slip: wp.vec3, friction: float, cohesion: float):
    """(psi, E) of a cracked particle at the gradient sum h (its slip held)."""
    E, Sb = strain_and_stress(h * L, lame_lambda, shear_modulus)
    S, psi, s, o = fault_stress(Sb, 0.5 * wp.ddot(Sb, E), g, n, slip, lame_lambda, shear_modulus, friction,
                                cohesion, 0)
    return psi, E


@wp.kernel
def cut_band_pairs(
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    reference_position: wp.array[wp.vec3],
    displacement_in: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
    damage: wp.array[wp.int32],
    fault_damage: wp.array[float],
    fault_normal: wp.array[wp.vec3],
    fault_slip: wp.array[wp.vec3],
    peak_shear: wp.array[float],
    threshold: wp.array[float],
    reform_in: wp.array[float],
    crack_damage: float,
    lame_lambda: float,
    shear_modulus: float,
    friction: float,
    residual_strength: float,
    cohesive: int,
    fracture_energy: float,
    shear_fracture_energy: float,
    length: float,
    restoring: int,
    # outputs
    pair_broken: wp.array[wp.uint8],
    band_rest: wp.array[float],
    last_strain: wp.array[wp.mat33],
    reform_out: wp.array[float],
):
    """The pairs of particle i whose ends are both complete cracks leave the continuum (BAND_PAIR), each
    contact's rest length the pair's present length. i's correction stays the intact one: re-formed over
    the pairs left it is near-singular deep in a band (the eigenvalue floor lets L grow 20-fold there, and
    a run at dx 5 mm blew up); with the intact L the strain over the pairs left is what the continuum still
    holds of i, and the forces (the same pairs, the same L) stay the gradient of the strain energy. The jump
    of i's strain energy at this displacement is booked into the re-forming energy (block comment).
    restoring = 1 (a state loaded, cracks made by hand): the band pairs marked again, the rest lengths of
    those without one set, nothing booked."""
    i = wp.tid()
    reform = reform_in[i]
    if fault_damage[i] >= crack_damage:
        ui = displacement[i]
        ui0 = displacement_in[i]
        xi = reference_position[i] + ui
        h_full = wp.mat33(0.0)
        h_cut = wp.mat33(0.0)
        h0_cut = wp.mat33(0.0)
        cut = int(0)
        for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
            j = neighbour_indices[k]
            broken = pair_broken[k]
            if broken == wp.uint8(0) and fault_damage[j] >= crack_damage:
                pair_broken[k] = BAND_PAIR
                if restoring != 0 and band_rest[k] > 0.0:
                    continue  # a loaded state's band pairs: their rest lengths and springs are the checkpoint's
                band_rest[k] = wp.length(xi - reference_position[j] - displacement[j])
                if restoring != 0:
                    continue  # cracks made by hand: the contact from here, nothing booked
                cut += 1
                h_full += wp.outer(displacement[j] - ui, pair_gradient[k])
            elif broken == wp.uint8(0):
                term = wp.outer(displacement[j] - ui, pair_gradient[k])
                h_full += term
                h_cut += term
                h0_cut += wp.outer(displacement_in[j] - ui0, pair_gradient[k])
        if cut > 0:
            L = particle_correction[i]
            M = float(-1.0)
            if cohesive != 0:
                G = shear_fracture_energy
                if damage[i] == 1:
                    G = fracture_energy
                M = degradation_factor(threshold[i], G, length)
            g = cohesive_degradation(fault_damage[i], M)
            n = fault_normal[i]
            cohesion = residual_strength * peak_shear[i]
            psi_full, E_full = band_energy_density(h_full, L, lame_lambda, shear_modulus, g, n, fault_slip[i], friction,
                                                   cohesion)
            psi_cut, E_cut = band_energy_density(h_cut, L, lame_lambda, shear_modulus, g, n, fault_slip[i], friction,
                                                 cohesion)
            reform += (psi_cut - psi_full) * particle_volume[i]
            psi0, E0 = band_energy_density(h0_cut, L, lame_lambda, shear_modulus, g, n, fault_slip[i], friction,
                                           cohesion)
            last_strain[i] = E0
    reform_out[i] = reform


def launch_cut_band_pairs(model, solver, law, state_in, state_out, restoring=False):
    mat = model.material
    wp.launch(cut_band_pairs, dim=model.particle_count,
              inputs=[model.neighbour_offsets, model.neighbour_indices, model.pair_gradient, model.particle_volume,
                      solver.particle_correction, model.particle_reference_position, state_in.particle_displacement,
                      state_out.particle_displacement, state_in.particle_damage, law.fault_damage, law.fault_normal,
                      law.fault_slip, law.fault_peak_shear, law.fault_threshold, state_in.particle_reform_energy,
                      CRACK_COMPLETE, mat.lame_lambda, mat.shear_modulus, law.friction, law.residual_strength,
                      int(law.cohesive), mat.fracture_energy, mat.shear_fracture_energy, law.phase_length,
                      int(restoring)],
              outputs=[solver.pair_broken, law.band_rest, law.fault_last_strain, state_out.particle_reform_energy],
              device=model.device)


@wp.kernel
def apply_band_contact(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_broken: wp.array[wp.uint8],
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    displacement: wp.array[wp.vec3],
    velocity: wp.array[wp.vec3],
    band_rest: wp.array[float],
    micromodulus: float,
    friction: float,
    dt: float,
    # outputs
    band_spring: wp.array[wp.vec3],
    band_energy: wp.array[float],
    friction_work: wp.array[float],
    force: wp.array[wp.vec3],
):
    """The frictional contacts of particle i's band pairs (the block comment above), added to its force."""
    i = wp.tid() + particle_offset
    Xi = reference_position[i]
    ui = displacement[i]
    vi = velocity[i]
    Vi = particle_volume[i]
    f = wp.vec3(0.0)
    energy = float(0.0)
    work = float(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        if pair_broken[k] != BAND_PAIR:
            continue
        j = neighbour_indices[k]
        X = Xi - reference_position[j]
        x = X + ui - displacement[j]
        R = wp.length(X)
        r = wp.length(x)
        gap = band_rest[k] - r
        if gap <= 0.0 or r < 1.0e-9 * R:
            band_spring[k] = wp.vec3(0.0)
            continue
        e = x / r
        stiffness = micromodulus * Vi * particle_volume[j] / R
        fn = stiffness * gap
        s = band_spring[k] + (vi - velocity[j]) * dt
        s = s - wp.dot(s, e) * e
        size = wp.length(s)
        cap = friction * fn
        if stiffness * size > cap:
            kept = cap / stiffness
            work += 0.5 * cap * (size - kept)
            s = s * (kept / size)
            size = kept
        band_spring[k] = s
        f += fn * e - stiffness * s
        energy += 0.25 * stiffness * (gap * gap + size * size)
    force[i] = force[i] + f
    band_energy[i] = energy
    friction_work[i] = friction_work[i] + work


def launch_band_contact(model, solver, law, state, dt):
    mat = model.material
    micromodulus = 18.0 * (mat.lame_lambda + 2.0 / 3.0 * mat.shear_modulus) / (3.141592653589793 * model.support_radius ** 4)
    launch_split(apply_band_contact, model, solver.threads,
                 inputs=[model.neighbour_offsets, model.neighbour_indices, solver.pair_broken,
                         model.particle_reference_position, model.particle_volume, state.particle_displacement,
                         state.particle_velocity, law.band_rest, micromodulus, law.friction, float(dt)],
                 outputs=[law.band_spring, law.band_energy, law.friction_work, state.particle_force])


