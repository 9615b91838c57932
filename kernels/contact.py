"""Contact of particles with rigid, free-slip planes (platens, walls).

A plane k has a unit normal n_k pointing into the specimen and passes through the point
p_k(t) = p0_k + v_k s_k(t), where s(t) ramps the speed up linearly over ramp_time
(s = t^2 / (2 t_r) for t < t_r, t - t_r / 2 after). A particle of radius r = dx/2 at x
overlaps the plane by g = r - (x - p) . n; the plane pushes it with the penalty force
f = k g n (normal only: free slip), k = penalty_factor E dx. The plane receives -f: the
per-particle normal forces are kept so that the reaction is summed in a fixed order.

A plane may instead be the end of an elastic bar (a split Hopkinson bar, gpdwarp/parts/shpb.py):
its travel s along n is then state (State.plane_travel, plane_speed), advanced each step by
update_bar_planes from the 1D characteristics of the bar (impedance Z = rho c A):
incident bar end ds/dt = 2 v_i(t) - F / Z, transmitted bar end ds/dt = -F / Z, F the plane's
total normal force on the specimen and v_i the incident wave's particle velocity. Rigid
cylinders may be fixed to a bar end (Cylinder.bar: the support pins of an NSCB on the
transmitted bar): they move with it, and its force sums theirs along the plane's normal.
"""

import warp as wp

from gpdwarp.kernels.launch import launch_split

wp.set_module_options({"enable_backward": False})


@wp.func
def ramped_travel(t: float, ramp_time: float):
    """Distance travelled [s * (m/s)] at unit speed with a linear speed ramp over ramp_time [s]."""
    if ramp_time <= 0.0:
        return t
    if t < ramp_time:
        return 0.5 * t * t / ramp_time
    return t - 0.5 * ramp_time


@wp.func
def ramped_speed(t: float, ramp_time: float):
    """Speed factor ds/dt in [0, 1] of ramped_travel."""
    if ramp_time <= 0.0 or t >= ramp_time:
        return 1.0
    return wp.max(t, 0.0) / ramp_time


# plane modes (Model.plane_mode): a prescribed motion, or the end of an incident or transmitted bar
PLANE_PRESCRIBED = wp.constant(0)
PLANE_INCIDENT_BAR = wp.constant(1)
PLANE_TRANSMITTED_BAR = wp.constant(2)


@wp.func
def bar_end_distance(X: wp.vec3, u: wp.vec3, point: wp.vec3, n: wp.vec3, travel: float):
    """Distance [m] of a particle's centre from a bar-end plane that has travelled `travel` along n,
    summed from small terms as for the prescribed planes."""
    return wp.dot(X - point, n) + wp.dot(u, n) - travel


@wp.func
def bar_cylinder_offset(X: wp.vec3, u: wp.vec3, point: wp.vec3, axis: wp.vec3, n: wp.vec3, travel: float):
    """(r_perp, |r_perp|): a particle centre's offset from the axis of a cylinder fixed to a bar
    end that has travelled `travel` along n, perpendicular to the axis (small terms first)."""
    r = (X - point) + (u - travel * n)
    r_perp = r - wp.dot(r, axis) * axis
    return r_perp, wp.length(r_perp)


@wp.func
def incident_pulse(t: float, pulse: wp.vec3):
    """Particle velocity [m/s] of the incident wave at the bar end: a trapezoid of amplitude
    pulse[0] rising linearly over pulse[1] [s] and falling over the same at the end of its
    duration pulse[2] [s] (a triangle when the duration is shorter than two rises); 0 outside."""
    amplitude = pulse[0]
    rise = pulse[1]
    duration = pulse[2]
    if t <= 0.0 or t >= duration:
        return 0.0
    if rise <= 0.0:
        return amplitude
    return amplitude * wp.min(1.0, wp.min(t / rise, (duration - t) / rise))


@wp.kernel
def update_bar_planes(
    reference_position: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
    plane_point: wp.array[wp.vec3],
    plane_normal: wp.array[wp.vec3],
    plane_mode: wp.array[wp.int32],
    plane_impedance: wp.array[float],
    plane_pulse: wp.array[wp.vec3],
    candidate_offsets: wp.array[wp.int32],
    candidate_index: wp.array[wp.int32],
    candidate_body: wp.array[wp.int32],
    cylinder_point: wp.array[wp.vec3],
    cylinder_axis: wp.array[wp.vec3],
    cylinder_radius: wp.array[float],
    particle_radius: float,
    stiffness: float,
    time: float,
    dt: float,
    travel_in: wp.array[float],
    speed_in: wp.array[float],
    # outputs
    travel_out: wp.array[float],
    speed_out: wp.array[float],
):
    """One thread per plane: the bar end's travel and speed at `time` (the end of the step).

    The force is linear in the travel while the set of particles in contact holds:
    F(s) = F0 + K (s - s0), F0 and K = stiffness x (particles in contact) at the new
    displacements and a travel s0. The travel is advanced by the backward Euler rule,
    s = s_in + dt ds/dt with ds/dt = a - F(s) / Z at the new time, solved for s exactly about s0;
    two Newton passes, from s0 = s_in + dt ds/dt_in (the particles near the end move as far per
    step as the contact's overlap: the set in contact is the predicted one's). Implicit and
    L-stable, so stable without ringing for any penalty stiffness against any bar (an explicit
    step would need dt < 2 Z / K = 0.2 dx / c_bar, below the solver's step; the trapezoidal rule
    rings against a bar much softer than the specimen); first order in dt, whose 0.1 us is
    small against any pulse. The particles summed are the plane's candidates (Model: those
    within BAR_CONTACT_DEPTH of it at t = 0), in index order: the result does not depend on
    threads, and the loop is a few hundred particles, not the specimen."""
    k = wp.tid()
    mode = plane_mode[k]
    s_in = travel_in[k]
    if mode == PLANE_PRESCRIBED:
        travel_out[k] = s_in
        speed_out[k] = speed_in[k]
        return
    n = plane_normal[k]
    p = plane_point[k]
    z = plane_impedance[k]
    drive = float(0.0)
    if mode == PLANE_INCIDENT_BAR:
        drive = 2.0 * incident_pulse(time, plane_pulse[k])
    s0 = s_in + dt * speed_in[k]
    speed = speed_in[k]
    for it in range(2):
        force = float(0.0)
        count = float(0.0)
        for c in range(candidate_offsets[k], candidate_offsets[k + 1]):
            i = candidate_index[c]
            b = candidate_body[c]
            if b < 0:
                distance = bar_end_distance(reference_position[i], displacement[i], p, n, s0)
                overlap = particle_radius - distance
                if overlap > 0.0:
                    force += stiffness * overlap
                    count += 1.0
            else:
                # a cylinder fixed to the end: its push along n, k g (e . n), and the overlap's
                # rate d g / d s = e . n (e the outward radial direction at the particle)
                r_perp, d = bar_cylinder_offset(reference_position[i], displacement[i], cylinder_point[b],
                                                cylinder_axis[b], n, s0)
                overlap = particle_radius + cylinder_radius[b] - d
                if overlap > 0.0 and d > 0.0:
                    en = wp.dot(r_perp, n) / d
                    force += stiffness * overlap * en
                    count += en * en
        contact = stiffness * count
        delta = (s_in - s0 + dt * (drive - force / z)) / (1.0 + dt * contact / z)
        speed = drive - (force + contact * delta) / z
        s0 = s0 + delta
    travel_out[k] = s0
    speed_out[k] = speed


def launch_bar_planes(model, state_in, state_out, time, dt):
    """Bar-end planes of `state_out` at `time` from `state_in` (nothing when the model has no bars)."""
    if model.bar_count == 0:
        return
    wp.launch(
        update_bar_planes,
        dim=model.plane_count,
        inputs=[model.particle_reference_position, state_out.particle_displacement, model.plane_point,
                model.plane_normal, model.plane_mode, model.plane_impedance, model.plane_pulse,
                model.bar_candidate_offsets, model.bar_candidate_index, model.bar_candidate_body,
                model.cylinder_point, model.cylinder_axis, model.cylinder_radius, model.particle_radius,
                model.plane_stiffness, float(time), float(dt), state_in.plane_travel, state_in.plane_speed],
        outputs=[state_out.plane_travel, state_out.plane_speed],
        device=model.device,
    )


@wp.kernel
def apply_plane_contact(
    reference_position: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
    plane_point: wp.array[wp.vec3],
    plane_normal: wp.array[wp.vec3],
    plane_velocity: wp.array[wp.vec3],
    plane_ramp_time: wp.array[float],
    plane_start_time: wp.array[float],
    plane_mode: wp.array[wp.int32],
    plane_travel: wp.array[float],
    plane_speed: wp.array[float],
    plane_speed_previous: wp.array[float],
    particle_radius: float,
    stiffness: float,
    time: float,
    dt: float,
    plane_force_previous: wp.array2d[float],
    # outputs
    force: wp.array[wp.vec3],
    plane_force: wp.array2d[float],
    external_work: wp.array[float],
):
    """Adds plane contact forces to force[i]; plane_force[i, k] is the normal force [N] of plane k on i.

    external_work[i] accumulates the work of the moving planes on particle i over the step
    that ends at `time`: trapezoidal in the force (start and end of the step), the plane
    speed taken at mid-step.
    """
    i = wp.tid()
    X = reference_position[i]
    u = displacement[i]
    f = force[i]
    work = float(0.0)
    t_mid = time - 0.5 * dt
    for k in range(plane_point.shape[0]):
        n = plane_normal[k]
        # distance from the plane summed from small terms: forming x = X + u first would
        # round the position to ~1e-9 m, a 1 N force noise at the penalty stiffness
        distance = float(0.0)
        speed = float(0.0)
        if plane_mode[k] == PLANE_PRESCRIBED:
            # from its start time on (0 for most planes: time - 0 is time, to the bit)
            start = plane_start_time[k]
            travel = ramped_travel(wp.max(time - start, 0.0), plane_ramp_time[k])
            distance = wp.dot(X - plane_point[k], n) + wp.dot(u, n) - travel * wp.dot(plane_velocity[k], n)
            if t_mid > start:
                speed = wp.dot(plane_velocity[k], n) * ramped_speed(t_mid - start, plane_ramp_time[k])
        else:
            # a bar end: its travel along n is state (update_bar_planes), speed at mid-step
            distance = bar_end_distance(X, u, plane_point[k], n, plane_travel[k])
            speed = 0.5 * (plane_speed[k] + plane_speed_previous[k])
        overlap = particle_radius - distance
        fn = float(0.0)
        if overlap > 0.0:
            fn = stiffness * overlap
            f += fn * n
        work += 0.5 * (fn + plane_force_previous[i, k]) * speed * dt
        plane_force[i, k] = fn
    force[i] = f
    external_work[i] = external_work[i] + work


def launch_plane_contact(model, state, time, dt, previous=None):
    """Plane forces on `state` at `time`; `previous` is the state at time - dt (its forces start the work sum)."""
    if model.plane_count == 0:
        return
    wp.launch(
        apply_plane_contact,
        dim=model.particle_count,
        inputs=[
            model.particle_reference_position,
            state.particle_displacement,
            model.plane_point,
            model.plane_normal,
            model.plane_velocity,
            model.plane_ramp_time,
            model.plane_start_time,
            model.plane_mode,
            state.plane_travel,
            state.plane_speed,
            (previous if previous is not None else state).plane_speed,
            model.particle_radius,
            model.plane_stiffness,
            float(time),
            float(dt),
            (previous if previous is not None else state).plane_force,
        ],
        outputs=[state.particle_force, state.plane_force, state.particle_external_work],
        device=model.device,
    )


# Particle-particle contact ---------------------------------------------------------------
#
# Pairs that do not interact through the continuum (one of them damaged, or two intact
# particles that were never neighbours; under a law whose reference pairs stay bonded,
# DamageLaw.reference_pairs_bonded, every reference pair belongs to the continuum, where a closed
# crack carries its compression, unless one end has left the sums: a released particle, interaction
# factor 0, meets its old neighbours as it meets any other) repel each other when their centres come closer
# than contact_distance, with the penalty f = k (d_c - r) x_ij / r, k = E dx. A damaged
# particle is traction free: at the lattice spacing dx > d_c it carries nothing, and only
# a closing of the crack by (dx - d_c) brings it into contact. Candidates come from a
# hash grid on the current positions, so fragments may fly anywhere.


@wp.kernel
def compute_current_positions(
    reference_position: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
    # outputs
    position: wp.array[wp.vec3],
):
    i = wp.tid()
    position[i] = reference_position[i] + displacement[i]


@wp.kernel
def apply_particle_contact(
    particle_offset: int,
    grid: wp.uint64,
    reference_position: wp.array[wp.vec3],
    position: wp.array[wp.vec3],
    damage: wp.array[wp.int32],
    interaction: wp.array[float],
    contact_distance: float,
    bonded_distance: float,
    stiffness: float,
    reference_neighbours_bonded: int,
    # outputs
    force: wp.array[wp.vec3],
):
    i = wp.tid() + particle_offset
    xi = position[i]
    Xi = reference_position[i]
    di = damage[i]
    f = wp.vec3(0.0)
    dc2 = contact_distance * contact_distance
    bonded2 = bonded_distance * bonded_distance
    query = wp.hash_grid_query(grid, xi, contact_distance)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        if j == i:
            continue
        d = xi - position[j]
        r2 = wp.dot(d, d)
        if r2 >= dc2:
            continue
        bonded_law = reference_neighbours_bonded != 0 or (di == 0 and damage[j] == 0)
        if bonded_law and interaction[i] > 0.0 and interaction[j] > 0.0:
            D = Xi - reference_position[j]
            if wp.dot(D, D) < bonded2:
                continue  # an unbroken pair: the continuum handles it
        r = wp.sqrt(r2)
        if r > 1.0e-9 * contact_distance:
            f += (stiffness * (contact_distance - r) / r) * d
    force[i] = force[i] + f


def launch_particle_contact(model, solver, state):
    d = model.device
    wp.launch(
        compute_current_positions,
        dim=model.particle_count,
        inputs=[model.particle_reference_position, state.particle_displacement],
        outputs=[solver.particle_position],
        device=d,
    )
    solver.contact_grid.build(solver.particle_position, model.contact_distance)
    # a gather over each particle's own candidates, writing only its force: split over threads
    launch_split(
        apply_particle_contact,
        model,
        solver.threads,
        inputs=[
            solver.contact_grid.id,
            model.particle_reference_position,
            solver.particle_position,
            state.particle_damage,
            solver.particle_interaction,
            model.contact_distance,
            model.support_radius,
            model.contact_stiffness,
            int(solver.law.reference_pairs_bonded),
        ],
        outputs=[state.particle_force],
    )


# Rigid cylinders (support pins, rollers, loading heads) -----------------------------------
#
# Cylinder k has its axis through c_k(t) = c0_k + v_k s_k(t) (the plane's speed ramp) along the
# unit vector a_k, radius R_k, and does not rotate. A particle of radius r at x, at distance
# d = |(x - c) - ((x - c) . a) a| from the axis, overlaps it by g = r + R - d and is pushed
# radially outwards, f_n = k g n, with k = PLANE_PENALTY_FACTOR E dx as for planes.
#
# A contact surface (ModelBuilder.set_contact_surface) moves the point that touches from the
# centre X + u to X + o_i + u (o_i fixed: the particle's point on the specimen's own outline; the
# particle turns little before it fails) and weighs the stiffness by w_i (its share of that
# outline over dx^2); a cushion scales it by s_k (Cylinder.stiffness_per_area over the
# penalty's). f_n = s_k w_i k g n; without them o = 0, w = s = 1 and nothing changes.
#
# Friction (mu_k > 0): regularised Coulomb, opposing the particle's sliding velocity v_t
# relative to the cylinder surface (v_rel = v - v_k ds/dt minus its normal part):
#     f_t = -min(mu f_n, m |v_t| / dt) v_t / |v_t|
# The cap m |v_t| / dt is the force that stops the sliding within one step: below the Coulomb
# limit the contact sticks instead of chattering about v_t = 0, which an explicit scheme would
# do with a plain sign(v_t) law. At dt = 0 (forces without a step) the friction force is zero.


@wp.kernel
def apply_cylinder_contact(
    reference_position: wp.array[wp.vec3],
    displacement: wp.array[wp.vec3],
    velocity: wp.array[wp.vec3],
    particle_mass: wp.array[float],
    cylinder_point: wp.array[wp.vec3],
    cylinder_axis: wp.array[wp.vec3],
    cylinder_radius: wp.array[float],
    cylinder_velocity: wp.array[wp.vec3],
    cylinder_ramp_time: wp.array[float],
    cylinder_friction: wp.array[float],
    cylinder_inside: wp.array[wp.int32],
    cylinder_bar: wp.array[wp.int32],
    cylinder_stiffness_scale: wp.array[float],
    contact_offset: wp.array[wp.vec3],
    contact_weight: wp.array[float],
    plane_normal: wp.array[wp.vec3],
    plane_travel: wp.array[float],
    plane_speed: wp.array[float],
    plane_speed_previous: wp.array[float],
    particle_radius: float,
    stiffness: float,
    time: float,
    dt: float,
    # outputs
    force: wp.array[wp.vec3],
    cylinder_force: wp.array2d[wp.vec3],
    external_work: wp.array[float],
):
    """Adds cylinder contact forces to force[i]; cylinder_force[i, k] is the force [N] of cylinder k on i.

    external_work[i] accumulates the work of the moving cylinders on particle i over the step
    that ends at `time` (cylinder speed taken at mid-step).
    """
    i = wp.tid()
    X = reference_position[i] + contact_offset[i]
    u = displacement[i]
    f = force[i]
    work = float(0.0)
    t_mid = time - 0.5 * dt
    weight = contact_weight[i]
    for k in range(cylinder_point.shape[0]):
        a = cylinder_axis[k]
        v_k = cylinder_velocity[k]
        bar = cylinder_bar[k]
        # the cylinder's velocity now and at mid-step: its own ramp, or the bar end's it is fixed to
        v_now = v_k * ramped_speed(time, cylinder_ramp_time[k])
        v_mid = v_k * ramped_speed(t_mid, cylinder_ramp_time[k])
        r_perp = wp.vec3(0.0)
        d = float(0.0)
        if bar < 0:
            # small terms first (u, travel) so that float32 keeps the overlap to ~1e-10 m (see planes)
            r = (X - cylinder_point[k]) + (u - ramped_travel(time, cylinder_ramp_time[k]) * v_k)
            r_perp = r - wp.dot(r, a) * a
            d = wp.length(r_perp)
        else:
            nb = plane_normal[bar]
            r_perp, d = bar_cylinder_offset(X, u, cylinder_point[k], a, nb, plane_travel[bar])
            v_now = plane_speed[bar] * nb
            v_mid = 0.5 * (plane_speed[bar] + plane_speed_previous[bar]) * nb
        overlap = particle_radius + cylinder_radius[k] - d
        if cylinder_inside[k] != 0:
            # a concave jaw: the particles stay inside its radius, pushed towards its axis
            overlap = d + particle_radius - cylinder_radius[k]
        fk = wp.vec3(0.0)
        if overlap > 0.0 and d > 0.0 and weight > 0.0:
            n = r_perp / d
            if cylinder_inside[k] != 0:
                n = -n
            fn = stiffness * overlap * weight * cylinder_stiffness_scale[k]
            fk = fn * n
            surface_velocity = v_now
            v_rel = velocity[i] - surface_velocity
            v_t = v_rel - wp.dot(v_rel, n) * n
            slip = wp.length(v_t)
            mu = cylinder_friction[k]
            if mu > 0.0 and dt > 0.0 and slip > 0.0:
                ft = wp.min(mu * fn, particle_mass[i] * slip / dt)
                fk -= (ft / slip) * v_t
            work += wp.dot(fk, v_mid) * dt
        f += fk
        cylinder_force[i, k] = fk
    force[i] = f
    external_work[i] = external_work[i] + work


def launch_cylinder_contact(model, state, time, dt, previous=None):
    """Cylinder forces on `state` at `time`; `previous` (the state at time - dt) gives the bar ends'
    speed at the step's start for the work of cylinders fixed to them."""
    if model.cylinder_count == 0:
        return
    wp.launch(
        apply_cylinder_contact,
        dim=model.particle_count,
        inputs=[
            model.particle_reference_position,
            state.particle_displacement,
            state.particle_velocity,
            model.particle_mass,
            model.cylinder_point,
            model.cylinder_axis,
            model.cylinder_radius,
            model.cylinder_velocity,
            model.cylinder_ramp_time,
            model.cylinder_friction,
            model.cylinder_inside,
            model.cylinder_bar,
            model.cylinder_stiffness_scale,
            model.particle_contact_offset,
            model.particle_contact_weight,
            model.plane_normal,
            state.plane_travel,
            state.plane_speed,
            (previous if previous is not None else state).plane_speed,
            model.particle_radius,
            model.cylinder_stiffness,
            float(time),
            float(dt),
        ],
        outputs=[state.particle_force, state.cylinder_force, state.particle_external_work],
        device=model.device,
    )
