"""Does a fracture energy stop the pulverisation? A crack-band softening experiment (docs/experiments/README.md).

NOT part of the package: this script swaps the stress and interaction-factor launchers of
kernels/stress.py and kernels/damage.py for the ones below, for this process only. In place of the
timed release, a failed particle softens with its strain: with k its current maximum principal
Green strain and k0 that strain when it failed,

    f = clamp(1 - (k - k0) / de, 0, 1)   (and f never grows),   de = 2 G_f / (sigma_t,i dx),

which is linear softening dissipating G_f per unit crack area in a band one particle wide
(Bazant and Oh 1983). sigma_t,i is the particle's Hoek-Brown uniaxial tensile strength, and
G_f = K_IC^2 / E = 70 J/m^2 for K_IC = 1.5 MPa m^0.5 (a mid-range rock value) and E = 32 GPa.
The patched stress kernel books no damage dissipation (kernels/stress.py does), so the energy
guard is switched off here.
"Damaged" counts every particle that has met the criterion, softened or not, so the fragment
count (intact particles only) is not meaningful under this law.

    .venv/bin/python docs/experiments/crack_band.py        # ~5 minutes on 2 cores
"""

import warp as wp

from gpdwarp.kernels.damage import failure_mode
from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import cauchy_stress, green_lagrange_strain, saint_venant_kirchhoff_stress, principal_values_descending
from gpdwarp.kernels import stress as stress_kernels, damage as damage_kernels

wp.set_module_options({"enable_backward": False})


@wp.kernel
def compute_stress_soft(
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
    damage_in: wp.array[wp.int32],
    damage_time_in: wp.array[float],
    interaction_in: wp.array[float],
    lame_lambda: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    damage_enabled: int,
    gf_over_dx: float,
    time: float,
    dt: float,
    kappa0: wp.array[float],
    f_soft: wp.array[float],
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    interaction_out: wp.array[float],
    particle_dirty: wp.array[wp.int32],
    damage_counter: wp.array[wp.int32],
):
    i = wp.tid() + particle_offset
    d_in = damage_in[i]
    damage_out[i] = d_in
    damage_time_out[i] = damage_time_in[i]
    start = neighbour_offsets[i]
    end = neighbour_offsets[i + 1]
    f_i = interaction_in[i]
    if f_i <= 0.0:
        interaction_out[i] = 0.0
        deformation_gradient[i] = wp.identity(n=3, dtype=float)
        stress[i] = wp.mat33(0.0)
        pk1_corrected[i] = wp.mat33(0.0)
        strain_energy[i] = 0.0
        return
    ui = displacement[i]
    h = wp.mat33(0.0)
    for k in range(start, end):
        j = neighbour_indices[k]
        if interaction_in[j] > 0.0 and pair_broken[k] == wp.uint8(0):
            h += wp.outer(displacement[j] - ui, pair_gradient[k])
    L = particle_correction[i]
    grad_u = h * L
    E = wp.mat33(green_lagrange_strain(wp.mat33d(grad_u)))
    F = wp.identity(n=3, dtype=float) + grad_u
    S = saint_venant_kirchhoff_stress(E, lame_lambda, shear_modulus)
    sigma = cauchy_stress(F, S)
    deformation_gradient[i] = F
    kappa = principal_values_descending(E)[0]
    sc = particle_sigma_c[i]
    sigma_t = 0.5 * sc * (wp.sqrt(hb_m * hb_m + 4.0 * hb_s) - hb_m)
    de = 2.0 * gf_over_dx / sigma_t
    if d_in == 0 and damage_enabled != 0 and particle_breakable[i] != 0:
        mode = failure_mode(sigma, sc, hb_m, hb_s)
        if mode != 0:
            damage_out[i] = mode
            damage_time_out[i] = time
            wp.atomic_add(damage_counter, 0, 1)
            kappa0[i] = kappa
            f_soft[i] = 1.0
    elif d_in != 0:
        fn = wp.min(f_soft[i], wp.clamp(1.0 - (kappa - kappa0[i]) / de, 0.0, 1.0))
        f_soft[i] = fn
        f_i = fn
        if fn <= 0.0:
            particle_dirty[i] = 1
            for k in range(start, end):
                particle_dirty[neighbour_indices[k]] = 1
    interaction_out[i] = f_i
    stress[i] = f_i * sigma
    pk1_corrected[i] = f_i * (F * S * L)
    strain_energy[i] = f_i * 0.5 * wp.ddot(S, E) * particle_volume[i]


FRACTURE_ENERGY = [70.0]


def _arrays(model, solver):
    if not hasattr(solver, "_f_soft"):
        solver._f_soft = wp.full(model.particle_count, 1.0, dtype=float, device=model.device)
        solver._kappa0 = wp.zeros(model.particle_count, dtype=float, device=model.device)
    return solver._kappa0, solver._f_soft


def launch_stress(model, solver, state_in, state_out, time, dt):
    kappa0, f_soft = _arrays(model, solver)
    launch_split(
        compute_stress_soft, model, solver.threads,
        inputs=[model.neighbour_offsets, model.neighbour_indices, model.pair_gradient, solver.pair_broken,
                model.particle_volume, solver.particle_correction, model.particle_sigma_c, model.particle_breakable,
                state_out.particle_displacement, state_in.particle_damage, state_in.particle_damage_time,
                solver.particle_interaction, model.material.lame_lambda, model.material.shear_modulus,
                model.material.hb_m, model.material.hb_s, int(solver.damage_enabled),
                FRACTURE_ENERGY[0] / model.dx, float(time), float(dt), kappa0, f_soft],
        outputs=[state_out.particle_deformation_gradient, state_out.particle_stress, solver.particle_pk1_corrected,
                 state_out.particle_strain_energy, state_out.particle_damage, state_out.particle_damage_time,
                 solver.particle_interaction_out, solver.particle_dirty, solver.damage_counter])


def launch_interaction_factor(model, solver, state, time):
    _, f_soft = _arrays(model, solver)
    wp.copy(solver.particle_interaction, f_soft)


stress_kernels.launch_stress = launch_stress
damage_kernels.launch_interaction_factor = launch_interaction_factor

if __name__ == "__main__":
    import gpdwarp.run.runner as runner
    from gpdwarp.scenarios.ucs import UCS

    runner.ENERGY_GUARD_BOUND = 1.0e9
    print("| G_f (J/m^2) | speed (m/s) | peak (MPa) | met the criterion | steps | stopped |")
    print("|---|---|---|---|---|---|")
    for speed in (2.0, 20.0):
        scene = UCS({"speed": speed, "omega": 20.0, "seed": 1, "damage_law": "particle"})
        s = runner.Run(scene, None, device="cpu", quiet=True).execute()
        print(f"| {FRACTURE_ENERGY[0]:g} | {speed:g} | {s['peak_stress'] / 1e6:.1f} | {s['damaged_fraction']:.1%} | "
              f"{s['steps']} | {s['stopped']} |", flush=True)
