"""Particle forces: stress divergence, hourglass control and artificial viscosity, one pass over pairs.

Stress divergence, pairwise antisymmetric (variationally consistent with the
deformation gradient of kernels/stress.py, so linear momentum is conserved):

    f_i = sum_j V_i V_j (P_i L_i + P_j L_j) grad_i W_ij = V_i sum_j (A_i + A_j) pair_gradient_ij

Zero-energy mode control (Ganzenmueller 2015, CMAME 286:87, eq. 20-24): with
x_ij = x_i - x_j and X_ij = X_i - X_j, the error of each particle's linear prediction of
its neighbour's position, projected on the pair, is penalised:

    delta_ij = ((F_i + F_j) X_ij - 2 x_ij) . x_ij / |x_ij|
    f_i += (alpha_hg / 2) E V_i V_j W(X_ij) / |X_ij|^2 delta_ij x_ij / |x_ij|

It vanishes for every affine deformation, so it does not change the elastic response.

Monaghan artificial viscosity (Monaghan 1992), for approaching pairs only:

    mu_ij = h v_ij . x_ij / (|x_ij|^2 + 0.01 h^2),  Pi_ij = (-alpha c mu_ij + beta mu_ij^2) / rho
    f_i += -m_i m_j Pi_ij grad_i W_ij

Under a law whose failed particles leave the sums (the particle law; the fault law's released cracks, and
its cut pairs) only bonded pairs interact
here: both interaction factors f > 0 as the stress kernel read them (`interaction`, the factors
at the step's time), so that the forces are those of the strain energy that kernel evaluated; a
particle that fails in this step with an instantaneous release has A = 0 already but keeps its
pairs until the next step's correction drops it. The hourglass penalty is scaled by the factors
after this step's failures (`interaction_after`), f_i f_j; fully released particles meet others
through contact only. The other laws keep every pair (the factors stay 1).

W(|X_ij|) and |grad W(|X_ij|)| are evaluated here from the reference distance (one
polynomial for both) rather than stored per pair. A stored per-pair weight costs 4 B x ~54
neighbours = 216 B per particle; the polynomial and its square root cost about 10% of this
kernel's time (docs/benchmarks.md, docs/experiments/kernel_timing.py), a trade made
for the memory goal of docs/benchmarks.md. The polynomial is evaluated from q and 1/h
(sph.wendland_c2_value_and_slope) and the current distance enters through one reciprocal
square root: without fast math every division is a division, and these save about 5% of the
kernel (docs/benchmarks.md, docs/experiments/force_kernel_ab.py).
"""

import warp as wp

from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.sph import wendland_c2_value_and_slope

# Warp's default CPU flags (wp.config.cpu_compiler_flags) cap LLVM's SLP vectoriser at a
# recursion depth of 4, which keeps compile times short. Without the cap it packs more of this
# kernel's 3x3 matrix arithmetic into SIMD instructions, and -O3 (Warp's CPU default is -O2)
# adds 3%: together 0.83-0.88 of the time with Warp's defaults on one and two threads, bit-identical
# forces (docs/experiments/force_kernel_flags.py, docs/benchmarks.md). The stress kernel gets
# slower without the cap (docs/experiments/stress_kernel_flags.py), so only this module lifts
# it. CUDA ignores CPU flags and compiles at -O3 by default.
SLP_DEPTH_CAP = " -mllvm=-slp-recursion-max-depth=4"
CPU_COMPILER_FLAGS = (wp.config.cpu_compiler_flags or "-march=native").replace(SLP_DEPTH_CAP, "")

wp.set_module_options({"enable_backward": False, "cpu_compiler_flags": CPU_COMPILER_FLAGS, "optimization_level": 3})


@wp.kernel
def compute_forces(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_broken: wp.array[wp.uint8],
    reference_position: wp.array[wp.vec3],
    particle_volume: wp.array[float],
    particle_mass: wp.array[float],
    displacement: wp.array[wp.vec3],
    velocity: wp.array[wp.vec3],
    deformation_gradient: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    interaction: wp.array[float],
    interaction_after: wp.array[float],
    smoothing_length: float,
    youngs_modulus: float,
    density: float,
    sound_speed: float,
    hourglass_alpha: float,
    viscosity_alpha: float,
    viscosity_beta: float,
    releases_particles: int,
    # outputs
    force: wp.array[wp.vec3],
    viscous_power: wp.array[float],
    hourglass_power: wp.array[float],
):
    i = wp.tid() + particle_offset
    f = wp.vec3(0.0)
    f_i = interaction_after[i]
    if interaction[i] <= 0.0:
        force[i] = f
        viscous_power[i] = 0.0
        hourglass_power[i] = 0.0
        return
    h = smoothing_length
    Xi = reference_position[i]
    ui = displacement[i]
    vi = velocity[i]
    Ai = pk1_corrected[i]
    Fi = deformation_gradient[i]
    Vi = particle_volume[i]
    mi = particle_mass[i]
    f_visc = wp.vec3(0.0)
    f_stress = wp.vec3(0.0)
    hg_scale = 0.5 * hourglass_alpha * youngs_modulus * f_i
    inv_h = 1.0 / h
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        j = neighbour_indices[k]
        f_j = float(1.0)
        g = pair_gradient[k]
        X_ij = Xi - reference_position[j]
        x_ij = X_ij + ui - displacement[j]
        if releases_particles != 0:
            # a law whose failed particles leave the sums (DamageLaw.releases_particles): only
            # bonded pairs, hourglass scaled by the interaction factors; other laws read none of these
            if interaction[j] <= 0.0 or pair_broken[k] != wp.uint8(0):
                continue
            f_j = interaction_after[j]
            f_stress += (Ai + pk1_corrected[j]) * g
        else:
            f_stress += (Ai + pk1_corrected[j]) * g
        r2 = wp.dot(x_ij, x_ij)
        if r2 < 1.0e-12 * h * h:
            continue
        inv_r = 1.0 / wp.sqrt(r2)
        e = x_ij * inv_r
        R2 = wp.dot(X_ij, X_ij)
        # W(R) [1/m^3] and -dW/dR [1/m^4] at the reference distance R
        w = wendland_c2_value_and_slope(wp.sqrt(R2) * inv_h, inv_h)
        if hourglass_alpha > 0.0:
            delta = wp.dot((Fi + deformation_gradient[j]) * X_ij, e) - 2.0 * r2 * inv_r
            # V_i V_j W(|X_ij|) / |X_ij|^2 [m]
            weight = Vi * particle_volume[j] * w[0] / R2
            f += (hg_scale * weight * delta * f_j) * e
        if viscosity_alpha > 0.0 or viscosity_beta > 0.0:
            vr = wp.dot(vi - velocity[j], x_ij)
            if vr < 0.0:
                mu = h * vr / (r2 + 0.01 * h * h)
                pi = (-viscosity_alpha * sound_speed * mu + viscosity_beta * mu * mu) / density
                # |grad_i W| at the reference distance; direction current
                dw = w[1]
                f_visc += (mi * particle_mass[j] * pi * dw) * e
    force[i] = Vi * f_stress + f + f_visc
    viscous_power[i] = wp.dot(f_visc, vi)
    hourglass_power[i] = wp.dot(f, vi)


def launch_forces(model, solver, state, force_out):
    launch_split(
        compute_forces,
        model,
        solver.threads,
        inputs=[
            model.neighbour_offsets,
            model.neighbour_indices,
            model.pair_gradient,
            solver.pair_broken,
            model.particle_reference_position,
            model.particle_volume,
            model.particle_mass,
            state.particle_displacement,
            state.particle_velocity,
            state.particle_deformation_gradient,
            solver.particle_pk1_corrected,
            solver.particle_interaction,
            solver.particle_interaction_out,
            model.smoothing_length,
            model.material.youngs_modulus,
            model.material.density,
            model.material.p_wave_speed,
            solver.hourglass_alpha,
            solver.viscosity_alpha,
            solver.viscosity_beta,
            int(solver.law.releases_particles),
        ],
        outputs=[force_out, solver.particle_viscous_power, solver.particle_hourglass_power],
    )
