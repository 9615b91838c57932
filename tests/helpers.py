"""Small builders shared by the tests."""

import numpy as np

from gpdwarp import GPDSolver, Material, ModelBuilder
from gpdwarp.core.geometry import cuboid


def block(size, dx, device, origin=(0.0, 0.0, 0.0), material=None, planes=(), **solver_options):
    """A cuboid of particles and its solver."""
    builder = ModelBuilder(material or Material(), dx)
    builder.add_particles(cuboid(size, dx, origin))
    for plane in planes:
        builder.add_plane(plane)
    model = builder.finalize(device)
    return model, GPDSolver(model, **solver_options)


def reference_positions(model):
    return model.reference_positions_host.astype(np.float64)


def set_displacement(state, u):
    state.particle_displacement.assign(np.asarray(u, dtype=np.float32))
    state.force_valid = False


def run_steps(solver, state_a, state_b, dt, steps, every=None, callback=None):
    """Advance `steps` steps, swapping states; calls callback(state) every `every` steps."""
    for k in range(steps):
        solver.step(state_a, state_b, dt)
        state_a, state_b = state_b, state_a
        if callback is not None and every and (k + 1) % every == 0:
            callback(state_a)
    return state_a, state_b


def total_energy(model, state):
    v = state.particle_velocity.numpy().astype(np.float64)
    kinetic = 0.5 * np.sum(model.particle_mass_host * np.einsum("ij,ij->i", v, v))
    strain = float(np.sum(state.particle_strain_energy.numpy(), dtype=np.float64))
    return kinetic, strain
