"""Deformation gradient, strain, stress and the per-step damage check, one pass over pairs.

Total-Lagrangian GPD/SPH (Bonet and Lok 1999; Ganzenmueller 2015):

    grad u_i = [sum_j V_j (u_j - u_i) (x) grad_i W_ij] L_i      (intact pairs only)
    F_i = I + grad u_i,  E_i = (F^T F - I)/2,  S_i = lambda tr E I + 2 mu E,  P_i = F_i S_i

The force kernel needs A_i = P_i L_i; it is formed here once per particle. A damaged
particle (in the state read at the start of the step) is traction free: zero stress,
zero A, and it takes no part in any sum. A particle that meets the criterion in this
step is written out as damaged; its neighbours' correction matrices are flagged for
recomputation before the next step.
"""

import warp as wp

from gpdwarp.kernels.damage import failure_mode
from gpdwarp.kernels.material import (
    cauchy_stress,
    green_lagrange_strain,
    saint_venant_kirchhoff_stress,
)

wp.set_module_options({"enable_backward": False})


@wp.kernel
def compute_stress(
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    particle_sigma_c: wp.array[float],
    displacement: wp.array[wp.vec3],
    damage_in: wp.array[wp.int32],
    damage_time_in: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    damage_enabled: int,
    time: float,
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    particle_dirty: wp.array[wp.int32],
):
    i = wp.tid()
    d_in = damage_in[i]
    damage_out[i] = d_in
    damage_time_out[i] = damage_time_in[i]
    if d_in != 0:
        deformation_gradient[i] = wp.identity(n=3, dtype=float)
        stress[i] = wp.mat33(0.0)
        pk1_corrected[i] = wp.mat33(0.0)
        strain_energy[i] = 0.0
        return
    ui = displacement[i]
    # The pair sum and the strain are formed in float64: under a large rotation grad u has
    # O(1) entries whose float32 round-off alone would give a spurious stress near 1e-6 E.
    h = wp.mat33d(0.0)
    start = neighbour_offsets[i]
    end = neighbour_offsets[i + 1]
    for k in range(start, end):
        j = neighbour_indices[k]
        if damage_in[j] == 0:
            h += wp.mat33d(wp.outer(displacement[j] - ui, pair_gradient[k]))
    L = particle_correction[i]
    grad_u_d = h * wp.mat33d(L)
    E = wp.mat33(green_lagrange_strain(grad_u_d))
    grad_u = wp.mat33(grad_u_d)
    F = wp.identity(n=3, dtype=float) + grad_u
    S = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    sigma = cauchy_stress(F, S)
    deformation_gradient[i] = F
    if damage_enabled != 0:
        mode = failure_mode(sigma, particle_sigma_c[i], hb_m, hb_s)
        if mode != 0:
            damage_out[i] = mode
            damage_time_out[i] = time
            stress[i] = wp.mat33(0.0)  # traction free from the step it fails
            pk1_corrected[i] = wp.mat33(0.0)
            strain_energy[i] = 0.0
            particle_dirty[i] = 1
            for k in range(start, end):
                particle_dirty[neighbour_indices[k]] = 1
            return
    stress[i] = sigma
    pk1_corrected[i] = F * S * L
    strain_energy[i] = 0.5 * wp.ddot(S, E) * particle_volume[i]


def launch_stress(model, solver, state_in, state_out, time):
    wp.launch(
        compute_stress,
        dim=model.particle_count,
        inputs=[
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_gradient,
            model.particle_volume,
            solver.particle_correction,
            model.particle_sigma_c,
            state_out.particle_displacement,
            state_in.particle_damage,
            state_in.particle_damage_time,
            model.material.lame_lambda,
            model.material.shear_modulus,
            model.material.hb_m,
            model.material.hb_s,
            int(solver.damage_enabled),
            float(time),
        ],
        outputs=[
            state_out.particle_deformation_gradient,
            state_out.particle_stress,
            solver.particle_pk1_corrected,
            state_out.particle_strain_energy,
            state_out.particle_damage,
            state_out.particle_damage_time,
            solver.particle_dirty,
        ],
        device=model.device,
    )
