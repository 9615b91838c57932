"""Velocity-Verlet (kick-drift-kick) time integration, second order and symplectic.

    v(n+1/2) = v(n) + dt/2 f(n)/m,  u(n+1) = u(n) + dt v(n+1/2),  v(n+1) = v(n+1/2) + dt/2 f(n+1)/m

The first half is `kick_drift`, the second `kick` after the forces at n+1 are known.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def kick_drift(
    particle_mass: wp.array[float],
    displacement_in: wp.array[wp.vec3],
    velocity_in: wp.array[wp.vec3],
    force_in: wp.array[wp.vec3],
    dt: float,
    # outputs
    displacement_out: wp.array[wp.vec3],
    velocity_out: wp.array[wp.vec3],
):
    i = wp.tid()
    v = velocity_in[i] + (0.5 * dt / particle_mass[i]) * force_in[i]
    velocity_out[i] = v
    displacement_out[i] = displacement_in[i] + dt * v


@wp.kernel
def kick(
    particle_mass: wp.array[float],
    force: wp.array[wp.vec3],
    viscous_power: wp.array[float],
    hourglass_power: wp.array[float],
    dissipation_in: wp.array[float],
    hourglass_in: wp.array[float],
    dt: float,
    # outputs
    velocity: wp.array[wp.vec3],
    dissipation_out: wp.array[float],
    hourglass_out: wp.array[float],
):
    """Second half kick; also accumulates the energy taken out by artificial viscosity and by the
    hourglass forces [J] (their power at the half-step velocity, times dt)."""
    i = wp.tid()
    velocity[i] = velocity[i] + (0.5 * dt / particle_mass[i]) * force[i]
    dissipation_out[i] = dissipation_in[i] - viscous_power[i] * dt
    hourglass_out[i] = hourglass_in[i] - hourglass_power[i] * dt


def launch_kick_drift(model, state_in, state_out, dt):
    wp.launch(
        kick_drift,
        dim=model.particle_count,
        inputs=[
            model.particle_mass,
            state_in.particle_displacement,
            state_in.particle_velocity,
            state_in.particle_force,
            float(dt),
        ],
        outputs=[state_out.particle_displacement, state_out.particle_velocity],
        device=model.device,
    )


def launch_kick(model, solver, state_in, state_out, dt):
    wp.launch(
        kick,
        dim=model.particle_count,
        inputs=[
            model.particle_mass,
            state_out.particle_force,
            solver.particle_viscous_power,
            solver.particle_hourglass_power,
            state_in.particle_viscous_dissipation,
            state_in.particle_hourglass_work,
            float(dt),
        ],
        outputs=[state_out.particle_velocity, state_out.particle_viscous_dissipation, state_out.particle_hourglass_work],
        device=model.device,
    )
