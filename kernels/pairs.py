"""The pair damage law (`damage_law = pair`): crack facets cut pairs, and cut pairs soften.

The paper's section 2.2 defines its interaction factor as "the level of interaction between
the i-th and the j-th particles" and starts damage when "the stress between the neighbouring
particles" meets the criterion (PHYSICS.md s.3, the pair reading). Here f is a per-pair weight
w_ij = (w_n, w_t) in [0, 1]^2 acting on the normal and tangential parts of the pair's relative
displacement, resolved on the crack facet that cut the pair (docs/fracture.md has the law for
users, docs/experiments/README.md what its variants measured):

1. **Trigger** (kernels/stress.py): an intact particle whose stress meets its 3D Hoek-Brown
   criterion gets one crack facet, for good: a disc of radius FACET_RADIUS dx whose plane lies
   FACET_OFFSET dx from the particle's centre, on the side where its neighbours pull harder
   across it (`facet_side`), so that the facet runs between lattice layers and two failures
   facing each other across a plane cut the same pairs. Mode by the size of the tension
   (`facet_mode_and_normal`): tensile when the most tensile principal stress is at least
   TENSILE_MODE_FRACTION of the particle's uniaxial tensile strength, with the normal along it;
   else shear, on the Coulomb plane of the Hoek-Brown tangent at the failure stress (normal at
   45 + phi/2 from sigma_1), of the two conjugate planes the one closer to the facets around it.
   Its strengths are the tractions it carried as it formed: a tensile facet's tensile strength
   is its normal traction, a shear facet's cohesion puts its shear traction on its Coulomb line.
2. **Cut** (`assign_facet_pairs`): every pair whose reference segment crosses a new facet's
   disc belongs to that facet from then on (its mode, time, normal and strengths), the
   particle's own pairs and its neighbours' alike.
3. **Softening** (`update_pair_softening`), every step: the traction the pair is asked to carry
   across its facet, t = (sigma_i + sigma_j) / 2 . n, against what the crack can carry:
   in tension (1 - q) x max(its tensile strength, the Hoek-Brown tension at the present
   compression along it); in shear (1 - q)(c + tan(phi) p) + q mu_r p under the pressure p,
   times w_n while the crack opens (an open crack carries no shear), mu_r = RESIDUAL_FRICTION.
   Where the demand exceeds the capacity the weight is scaled down by their ratio. The energy
   each weight change frees at fixed displacement (first order: the pair's force times the
   change of its effective relative displacement) is spent from the pair's budget, its share
   of the fracture energy (G_I for tensile facets, G_II for shear facets) over a unit of crack
   area (FACET_MOMENT_DENSITY): q = spent / budget. A pair is broken at q = 1, once both its
   weights are below BROKEN_WEIGHT (no traction left), or once its relative displacement
   across the facet has passed the cohesive law's critical opening and slip, w_c = 2 G / its
   tensile strength and 2 G_II / its cohesion (sqrt((d_n+ / w_I)^2 + (d_t / w_II)^2) >= 1);
   a broken pair opens freely and slides on friction.
4. **Closure** (`effective_relative_displacement`): while a cut pair is shorter along the
   facet normal than in the reference configuration (d . n < 0, the crack closed), its normal
   part keeps its full weight: closed cracks carry compression, from zero gap and with the
   rock's own stiffness, and no more.

5. **Crack tracking** (an option, `crack_tracking`): a failure within TRACKING_BAND dx of a
   neighbour's facet plane continues that crack in its plane (`continued_facet`), one beside a
   crack is shielded by it and gets no facet (`crack_tracking`).

A tensile facet's tangential weight stays 1 until the crack opens, so a crack parallel to the
load takes none of the axial load its pairs carry across it (a weight on the whole pair makes a
failed particle a soft inclusion that over-loads its neighbours). The deformation gradient and
the forces use the same effective relative displacement (kernels/stress.py, kernels/forces.py),
so for fixed weights the scheme conserves energy; the energy a weight change frees at fixed
displacement is booked exactly, per particle, as damage dissipation (GPDSolver.step).

Pairs are updated from their lower-index end and written at both ends through the model's
`pair_twin` map; a pair is cut by at most one facet, the first (ties: the lowest particle
index, deterministic on every device).
"""

import warp as wp

from gpdwarp.kernels.facets import (
    NO_FACET,
    effective_relative_displacement,
    facet_score,
    is_cut,
    oriented_normal,
    pair_facet_normal,
    principal_axes,
    coulomb_angle,
    segment_crosses_facet,
)
from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import RESIDUAL_FRICTION, TENSILE_MODE_FRACTION, cauchy_stress, failure_mode
from gpdwarp.kernels.stress import strain_and_stress

wp.set_module_options({"enable_backward": False})

# the facet disc: radius in dx (facets of neighbouring failures overlap into one surface) and
# its plane's offset from the particle's centre in dx (between two lattice layers)
FACET_RADIUS = 1.2
FACET_OFFSET = 0.5
# normal and tangential moments (X_ij . n)(grad W_ij . n) V_j and X_ij . grad W_ij V_j - that, summed
# over the pairs that cross a unit area of a plane, in units of 1 / dx^2 (h = 1.2 dx, cubic
# lattice; 0.50-0.54 and 0.38-0.49 over the normals x, xy, xyz and a 15 degree tilt, measured
# by tests/test_pair_law.py): a pair's share of the fracture energy of its facet
FACET_MOMENT_DENSITY = (0.53, 0.45)
# crack tracking: a failing particle within this distance [dx] of a neighbour's facet plane
# continues that crack (the two layers that face a plane between lattice layers lie at 0.5 dx)
TRACKING_BAND = 0.75
# a cut pair whose weights have both fallen below this carries no traction any more: broken
BROKEN_WEIGHT = 0.01
# the tensile mode (by the size of the tension) and the residual friction are kernels/material.py's


@wp.func
def crack_tracking(i: int, dx: float, neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                   reference_position: wp.array[wp.vec3], damage: wp.array[wp.int32], facet_normal: wp.array[wp.vec3]):
    """What a failure of particle i may do near the cracks that exist (crack tracking; Cervera
    and Chiumenti 2006 for smeared cracks): (action, q). 0: no facet within its kernel support,
    nucleate a crack of its own. 1: it lies next to the plane of neighbour q's facet (within
    TRACKING_BAND dx of it): continue that crack in its plane. 2: it lies beside a crack: the
    crack shields it, no facet. facet_normal holds signed normals (the facet's plane passes
    FACET_OFFSET dx from its particle along it)."""
    Xi = reference_position[i]
    best = float(1.0e30)
    q_best = int(-1)
    near = int(0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        q = neighbour_indices[k]
        if damage[q] == 0:
            continue
        n = facet_normal[q]
        if wp.dot(n, n) < 0.5:
            continue  # a cavity made by hand: no plane to continue
        near = 1
        rel = Xi - (reference_position[q] + FACET_OFFSET * dx * n)
        s = wp.dot(rel, n)
        if wp.abs(s) <= TRACKING_BAND * dx:
            r = wp.length(rel - s * n)
            if r < best:
                best = r
                q_best = q
    if q_best >= 0:
        return 1, q_best
    if near != 0:
        return 2, -1
    return 0, -1


@wp.func
def continued_facet(i: int, q: int, sigma: wp.mat33, dx: float, reference_position: wp.array[wp.vec3],
                    damage: wp.array[wp.int32], facet_normal: wp.array[wp.vec3], facet_strength: wp.array[wp.vec3],
                    cohesion_ratio: float, tensile_ratio: float, sigma_c: float):
    """The facet of particle i continuing the crack of neighbour q in its plane: q's mode, the
    normal signed so that i's facet lies in q's plane, and strengths from i's traction on that
    plane as it fails (as for a nucleated facet), q's friction coefficient."""
    n = facet_normal[q]
    rel = reference_position[i] - (reference_position[q] + FACET_OFFSET * dx * n)
    if wp.dot(rel, n) > 0.0:
        n = -n
    traction = sigma * n
    tn = wp.dot(traction, n)
    tau = wp.length(traction - tn * n)
    friction = facet_strength[q][2]
    if damage[q] == 1:
        return 1, n, wp.vec3(wp.max(tn, 0.01 * tensile_ratio * sigma_c), cohesion_ratio * sigma_c, friction)
    cohesion = wp.max(tau - friction * wp.max(-tn, 0.0), 0.01 * cohesion_ratio * sigma_c)
    return 2, n, wp.vec3(tensile_ratio * sigma_c, cohesion, friction)


@wp.func
def facet_side(i: int, n: wp.vec3, dx: float, neighbour_offsets: wp.array[wp.int32],
               neighbour_indices: wp.array[wp.int32], reference_position: wp.array[wp.vec3],
               stress: wp.array[wp.mat33]):
    """n or -n: towards the side of i where its neighbours pull harder across the plane with
    normal n (their mean normal stress n . sigma . n), so that the facet lies between i and the
    more tensile side, and two failures facing each other across a plane cut the same pairs."""
    plus = float(0.0)
    minus = float(0.0)
    Xi = reference_position[i]
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        s = wp.dot(reference_position[j] - Xi, n)
        if wp.abs(s) > 0.5 * dx:
            tension = wp.dot(n, stress[j] * n)
            if s > 0.0:
                plus += tension
            else:
                minus += tension
    if minus > plus:
        return -n
    return n


@wp.func
def facet_mode_and_normal(i: int, sigma: wp.mat33, sigma_c: float, hb_m: float, hb_s: float, tensile_ratio: float,
                          cohesion_ratio: float, neighbour_offsets: wp.array[wp.int32],
                          neighbour_indices: wp.array[wp.int32], damage: wp.array[wp.int32],
                          facet_normal: wp.array[wp.vec3]):
    """Failure mode (1 tensile, 2 shear), oriented facet normal and facet strengths (tensile
    strength, cohesion [Pa], friction coefficient) of particle i failing at the tension-positive
    Cauchy stress sigma [Pa]. The strengths are the tractions the facet carried as it formed
    (the criterion was met there): a tensile facet's tensile strength is its normal traction,
    a shear facet's cohesion puts its resolved shear traction on its Coulomb line."""
    t_max, t_min, axis_max, axis_min = principal_axes(sigma)
    # compression-positive s1 = -t_min along axis_min, s3 = -t_max along axis_max
    theta = coulomb_angle(-t_max, sigma_c, hb_m, hb_s)
    friction = wp.tan(2.0 * theta - 0.5 * wp.pi)  # tan phi, phi = 2 theta - 90 deg
    if t_max >= TENSILE_MODE_FRACTION * tensile_ratio * sigma_c:
        strength = wp.vec3(wp.max(t_max, 0.01 * tensile_ratio * sigma_c), cohesion_ratio * sigma_c, friction)
        return 1, oriented_normal(axis_max), strength
    a = wp.cos(theta) * axis_min
    b = wp.sin(theta) * axis_max
    n_plus = oriented_normal(a + b)
    n_minus = oriented_normal(a - b)
    s_plus = facet_score(i, n_plus, neighbour_offsets, neighbour_indices, damage, facet_normal)
    s_minus = facet_score(i, n_minus, neighbour_offsets, neighbour_indices, damage, facet_normal)
    n = n_minus
    if s_plus > s_minus or (s_plus == s_minus and wp.randi(wp.rand_init(20261216, i)) % 2 == 0):
        # the plane that continues the facets around; with none around, either (by the index)
        n = n_plus
    traction = sigma * n
    tn = wp.dot(traction, n)
    tau = wp.length(traction - tn * n)
    cohesion = wp.max(tau - friction * wp.max(-tn, 0.0), 0.01 * cohesion_ratio * sigma_c)
    return 2, n, wp.vec3(tensile_ratio * sigma_c, cohesion, friction)


@wp.func
def tensile_capacity(s1: float, sigma_c: float, hb_m: float, hb_s: float):
    """Tension [Pa, > 0] that fails the rock across a plane parallel to a compression s1 [Pa,
    compression-positive]: the Hoek-Brown root (s1 - s3)^2 = m sigma_c s3 + s sigma_c^2 for s3 < 0
    (sigma_t at s1 = 0, falling as s1 grows)."""
    b = 2.0 * wp.max(s1, 0.0) + hb_m * sigma_c
    c = s1 * s1 - hb_s * sigma_c * sigma_c
    return wp.max(-0.5 * (b - wp.sqrt(wp.max(b * b - 4.0 * c, 0.0))), 0.0)


@wp.kernel
def assign_facet_pairs(
    reference_position: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_twin: wp.array[wp.int32],
    particle_breakable: wp.array[wp.int32],
    damage_time: wp.array[float],
    facet_normal: wp.array[wp.vec3],
    time: float,
    facet_radius: float,
    facet_offset: float,
    # outputs
    facet_flag: wp.array[wp.int32],
    pair_facet: wp.array[wp.int32],
    pair_softening: wp.array[float],
):
    """For each flagged particle a (a facet appeared at a neighbour or at a itself in the step
    ending at `time`): its uncut pairs that cross one of those facets are cut by it."""
    a = wp.tid()
    if facet_flag[a] == 0:
        return
    facet_flag[a] = 0
    start = neighbour_offsets[a]
    end = neighbour_offsets[a + 1]
    Xa = reference_position[a]
    # the new facets: a's own and its neighbours' (the nearer end of a crossing pair is within
    # the kernel support of the facet's particle, so every crossing pair is seen from one end)
    for s in range(start - 1, end):
        p = a
        if s >= start:
            p = neighbour_indices[s]
        if damage_time[p] != time:
            continue
        n = facet_normal[p]
        centre = reference_position[p] + facet_offset * n
        for k in range(start, end):
            if pair_facet[k] != NO_FACET:
                continue
            b = neighbour_indices[k]
            if particle_breakable[a] == 0 and particle_breakable[b] == 0:
                continue  # pairs within the unbreakable layers stay whole
            if segment_crosses_facet(Xa, reference_position[b], centre, n, facet_radius):
                t = pair_twin[k]
                wp.atomic_min(pair_facet, k, p)
                wp.atomic_min(pair_facet, t, p)
                pair_softening[k] = 0.0
                pair_softening[t] = 0.0


@wp.kernel
def update_pair_softening(
    particle_offset: int,
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    displacement: wp.array[wp.vec3],
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_twin: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    damage: wp.array[wp.int32],
    facet_normal: wp.array[wp.vec3],
    facet_strength: wp.array[wp.vec3],
    pair_facet: wp.array[wp.int32],
    pair_weight: wp.array[wp.vec2],
    particle_sigma_c: wp.array[float],
    hb_m: float,
    hb_s: float,
    normal_budget: float,
    tangential_budget: float,
    fracture_energy: float,
    shear_fracture_energy: float,
    residual_friction: float,
    time: float,
    # outputs
    pair_softening: wp.array[float],
    pair_break_time: wp.array[float],
    pair_weight_next: wp.array[wp.vec2],
    particle_dirty: wp.array[wp.int32],
):
    """New weights (into pair_weight_next) of the cut pairs owned by each particle (the lower
    index of the pair); particles whose pair weights change are flagged in particle_dirty.

    stress and pk1_corrected are those of the step's start, displacement that after the drift.
    normal_budget = G_I dx^2 / (normal moment per dx^2 of the pairs crossing a plane), and
    tangential_budget the same for G_II (FACET_MOMENT_DENSITY)."""
    a = wp.tid() + particle_offset
    Xa = reference_position[a]
    ua = displacement[a]
    for k in range(neighbour_offsets[a], neighbour_offsets[a + 1]):
        b = neighbour_indices[k]
        p = pair_facet[k]
        if b < a or p == NO_FACET:
            continue
        t = pair_twin[k]
        w_old = pair_weight[k]
        q_old = pair_softening[k]
        X_ab = reference_position[b] - Xa
        n = pair_facet_normal(Xa, reference_position[b], facet_normal[p])
        g = pair_gradient[k]
        # the pair's energy budget: its share of G over a unit of crack area
        moment_n = wp.dot(X_ab, n) * wp.dot(g, n)
        budget = normal_budget * moment_n
        if damage[p] == 2:
            budget = tangential_budget * (wp.dot(X_ab, g) - moment_n)
        budget = wp.max(budget, 1.0e-30)
        # the traction the pair is asked to carry across the facet, and what the crack can carry
        traction = 0.5 * (stress[a] + stress[b]) * n
        tn = wp.dot(traction, n)
        tau = wp.length(traction - tn * n)
        pressure = wp.max(-tn, 0.0)
        strength = facet_strength[p]  # (tensile strength, cohesion, friction coefficient) of the facet
        # tension across the facet that the rock carries under its present compression along it
        # (Hoek-Brown; the facet's own tensile strength if that is lower)
        mean = 0.5 * (stress[a] + stress[b])
        s1 = -wp.min(mean[0, 0], wp.min(mean[1, 1], mean[2, 2]))
        capacity_n = (1.0 - q_old) * wp.max(strength[0], tensile_capacity(s1, particle_sigma_c[p], hb_m, hb_s))
        # an opening crack carries shear in proportion to what it still carries across
        cohesion = (1.0 - q_old) * (strength[1] + strength[2] * pressure)
        if tn > 0.0:
            cohesion *= w_old[0]
        capacity_t = cohesion + q_old * residual_friction * pressure
        w = w_old
        if tn > capacity_n:
            w = wp.vec2(w[0] * capacity_n / tn, w[1])
        if tau > capacity_t:
            w = wp.vec2(w[0], w[1] * capacity_t / tau)
        # the energy this weight change frees (first order in the change): V f . delta d_eff,
        # f = (A_a + A_b) g the pair's force, d_eff its effective relative displacement
        d = displacement[b] - ua
        dn = wp.dot(d, n)
        f = (pk1_corrected[a] + pk1_corrected[b]) * g
        change = (w[1] - w_old[1]) * (d - dn * n)
        if dn >= 0.0:
            change += (w[0] - w_old[0]) * dn * n
        freed = -particle_volume[a] * wp.dot(f, change)
        q = q_old
        if freed > 0.0:
            q = wp.min(q_old + freed / budget, 1.0)
        # a crack opened or slid past the critical opening of its cohesive law, w_c = 2 G / strength,
        # has no cohesion left across it, whatever the weights' energy says (pairs near the edge
        # of the kernel support barely load their particles and would never spend their budget)
        opening = wp.max(dn, 0.0) * strength[0] / (2.0 * fracture_energy)
        sliding = wp.length(d - dn * n) * strength[1] / (2.0 * shear_fracture_energy)
        if wp.max(w[0], w[1]) < BROKEN_WEIGHT or opening * opening + sliding * sliding >= 1.0:
            q = 1.0  # no traction left: broken, whatever the budget says
        if q >= 1.0 and q_old < 1.0:
            # cohesion spent: the crack opens freely and slides on friction
            w = wp.vec2(0.0, w[1])
            pair_break_time[k] = time
            pair_break_time[t] = time
        pair_softening[k] = q
        pair_softening[t] = q
        pair_weight_next[k] = w
        pair_weight_next[t] = w
        if w[0] != w_old[0] or w[1] != w_old[1]:
            particle_dirty[a] = 1
            particle_dirty[b] = 1


def launch_assign_facet_pairs(model, solver, law, state, time):
    """After the stress kernel of the step ending at `time` has created facets (one launch:
    on the CPU the few flagged particles are visited in a fixed order)."""
    wp.launch(
        assign_facet_pairs,
        dim=model.particle_count,
        inputs=[
            model.particle_reference_position,
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_twin,
            model.particle_breakable,
            state.particle_damage_time,
            law.particle_facet_normal,
            float(time),
            FACET_RADIUS * model.dx,
            FACET_OFFSET * model.dx,
        ],
        outputs=[law.particle_facet_flag, law.pair_facet, law.pair_softening],
        device=model.device,
    )


def launch_update_pair_softening(model, solver, law, state_in, state_out, time):
    """Weights for the step ending at `time` from the displacement of state_out (after the drift)."""
    mat = model.material
    launch_split(
        update_pair_softening,
        model,
        solver.threads,
        inputs=[
            model.particle_reference_position,
            model.particle_volume,
            state_out.particle_displacement,
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_twin,
            model.pair_gradient,
            state_in.particle_stress,
            solver.particle_pk1_corrected,
            state_in.particle_damage,
            law.particle_facet_normal,
            law.particle_facet_strength,
            law.pair_facet,
            law.pair_weight,
            model.particle_sigma_c,
            mat.hb_m,
            mat.hb_s,
            mat.fracture_energy * model.dx**2 / FACET_MOMENT_DENSITY[0],
            mat.shear_fracture_energy * model.dx**2 / FACET_MOMENT_DENSITY[1],
            mat.fracture_energy,
            mat.shear_fracture_energy,
            RESIDUAL_FRICTION,
            float(time),
        ],
        outputs=[law.pair_softening, law.pair_break_time, law.pair_weight_next, solver.particle_dirty],
    )


# The pair law's stress pass ------------------------------------------------------------------
#
# No particle is ever traction free: the pair weights enter the deformation gradient through
# each pair's effective relative displacement (closed cracks carry their normal compression),
# the correction matrices stay those of the intact reference configuration, and a particle that
# meets the criterion gets a crack facet instead of a release.


@wp.func
def weighted_gradient_sum(
    i: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_weight: wp.array[wp.vec2],
    pair_facet: wp.array[wp.int32],
    facet_normal: wp.array[wp.vec3],
    reference_position: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
):
    """sum_j d_eff(u_j - u_i) (x) V_j grad_i W_ij, d_eff of kernels/pairs.py for cut pairs."""
    ui = displacement[i]
    Xi = reference_position[i]
    h = wp.mat33(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        d = displacement[j] - ui
        w = pair_weight[k]
        if is_cut(w):
            n = pair_facet_normal(Xi, reference_position[j], facet_normal[pair_facet[k]])
            d = effective_relative_displacement(d, w, n)
        h += wp.outer(d, pair_gradient[k])
    return h


@wp.kernel
def compute_energy_before_pairs(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_weight: wp.array[wp.vec2],
    pair_facet: wp.array[wp.int32],
    facet_normal: wp.array[wp.vec3],
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    displacement: wp.array[wp.vec3],
    particle_dirty: wp.array[wp.int32],
    lame_lambda: float,
    shear_modulus: float,
    # outputs
    energy_before: wp.array[float],
):
    """V psi of each particle whose pair weights change in this step, with the weights before
    the change at this step's displacement; -1 elsewhere. compute_stress_pairs books the
    difference to the value with the new weights as damage dissipation."""
    i = wp.tid() + particle_offset
    energy_before[i] = -1.0
    if particle_dirty[i] == 0:
        return
    h = weighted_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_weight, pair_facet,
                              facet_normal, reference_position, displacement)
    E, S = strain_and_stress(h * particle_correction[i], lame_lambda, shear_modulus)
    energy_before[i] = 0.5 * wp.ddot(S, E) * particle_volume[i]


@wp.kernel
def compute_stress_pairs(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_weight: wp.array[wp.vec2],
    pair_facet: wp.array[wp.int32],
    facet_normal_in: wp.array[wp.vec3],
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    particle_sigma_c: wp.array[float],
    particle_breakable: wp.array[wp.int32],
    displacement: wp.array[wp.vec3],
    damage_in: wp.array[wp.int32],
    damage_time_in: wp.array[float],
    energy_before: wp.array[float],
    damage_dissipation_in: wp.array[float],
    stress_in: wp.array[wp.mat33],
    lame_lambda: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    tensile_ratio: float,
    cohesion_ratio: float,
    dx: float,
    crack_tracking_on: int,
    facet_strength_in: wp.array[wp.vec3],
    time: float,
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    damage_dissipation_out: wp.array[float],
    facet_normal: wp.array[wp.vec3],
    facet_strength: wp.array[wp.vec3],
    facet_flag: wp.array[wp.int32],
    particle_dirty: wp.array[wp.int32],
    damage_counter: wp.array[wp.int32],
):
    """Stress of the pair law; an intact breakable particle meeting the criterion gets its facet
    (mode into damage_out, time, normal) and flags itself and its neighbours for the cut."""
    i = wp.tid() + particle_offset
    d_in = damage_in[i]
    damage_out[i] = d_in
    damage_time_out[i] = damage_time_in[i]
    h = weighted_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_weight, pair_facet,
                              facet_normal_in, reference_position, displacement)
    L = particle_correction[i]
    grad_u = h * L
    E, S = strain_and_stress(grad_u, lame_lambda, shear_modulus)
    F = wp.identity(n=3, dtype=float) + grad_u
    sigma = cauchy_stress(F, S)
    deformation_gradient[i] = F
    stress[i] = sigma
    pk1_corrected[i] = F * S * L
    psi_V = 0.5 * wp.ddot(S, E) * particle_volume[i]
    strain_energy[i] = psi_V
    dissipated = damage_dissipation_in[i]
    if energy_before[i] >= 0.0:
        # the energy the weight changes of this step freed at fixed displacement
        dissipated += energy_before[i] - psi_V
        particle_dirty[i] = 0
    damage_dissipation_out[i] = dissipated
    if d_in == 0 and particle_breakable[i] != 0:
        sigma_c = particle_sigma_c[i]
        if failure_mode(sigma, sigma_c, hb_m, hb_s) != 0:
            # neighbours' facets as of the step's start (damage_in): the same on any thread count
            action = int(0)
            q = int(-1)
            if crack_tracking_on != 0:
                action, q = crack_tracking(i, dx, neighbour_offsets, neighbour_indices, reference_position, damage_in,
                                           facet_normal_in)
            if action != 2:
                mode = int(0)
                n = wp.vec3(0.0)
                strength = wp.vec3(0.0)
                if action == 1:
                    mode, n, strength = continued_facet(i, q, sigma, dx, reference_position, damage_in, facet_normal_in,
                                                        facet_strength_in, cohesion_ratio, tensile_ratio, sigma_c)
                else:
                    mode, n, strength = facet_mode_and_normal(i, sigma, sigma_c, hb_m, hb_s, tensile_ratio,
                                                              cohesion_ratio, neighbour_offsets, neighbour_indices,
                                                              damage_in, facet_normal_in)
                    n = facet_side(i, n, dx, neighbour_offsets, neighbour_indices, reference_position, stress_in)
                damage_out[i] = mode
                damage_time_out[i] = time
                facet_normal[i] = n
                facet_strength[i] = strength
                wp.atomic_add(damage_counter, 0, 1)
                facet_flag[i] = 1
                for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
                    facet_flag[neighbour_indices[k]] = 1


def launch_energy_before_pairs(model, solver, law, state_out):
    """Before this step's new pair weights replace the old: see compute_energy_before_pairs."""
    launch_split(
        compute_energy_before_pairs,
        model,
        solver.threads,
        inputs=[
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_gradient,
            law.pair_weight,
            law.pair_facet,
            law.particle_facet_normal,
            model.particle_reference_position,
            model.particle_volume,
            solver.particle_correction,
            state_out.particle_displacement,
            solver.particle_dirty,
            model.material.lame_lambda,
            model.material.shear_modulus,
        ],
        outputs=[law.particle_energy_before_reform],
    )


def launch_stress_pairs(model, solver, law, state_in, state_out, time):
    launch_split(
        compute_stress_pairs,
        model,
        solver.threads,
        inputs=[
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_gradient,
            law.pair_weight,
            law.pair_facet,
            law.particle_facet_normal,
            model.particle_reference_position,
            model.particle_volume,
            solver.particle_correction,
            model.particle_sigma_c,
            model.particle_breakable,
            state_out.particle_displacement,
            state_in.particle_damage,
            state_in.particle_damage_time,
            law.particle_energy_before_reform,
            state_in.particle_damage_dissipation,
            state_in.particle_stress,
            model.material.lame_lambda,
            model.material.shear_modulus,
            model.material.hb_m,
            model.material.hb_s,
            model.material.tensile_strength_ratio,
            model.material.cohesion_ratio,
            model.dx,
            int(law.crack_tracking),
            law.particle_facet_strength,
            float(time),
        ],
        outputs=[
            state_out.particle_deformation_gradient,
            state_out.particle_stress,
            solver.particle_pk1_corrected,
            state_out.particle_strain_energy,
            state_out.particle_damage,
            state_out.particle_damage_time,
            state_out.particle_damage_dissipation,
            law.particle_facet_normal,
            law.particle_facet_strength,
            law.particle_facet_flag,
            solver.particle_dirty,
            solver.damage_counter,
        ],
    )
