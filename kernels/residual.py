"""The residual-strength damage law (`damage_law = residual`): a failed particle keeps a frictional strength.

A particle that meets its 3D Hoek-Brown criterion loses its cohesion for good but not its
friction: from then on it is a cohesionless Drucker-Prager material with a tension cut-off,
elastic-perfectly plastic on the Saint Venant-Kirchhoff law with a plastic strain E_p
(symmetric, per particle; zero while intact):

    S = C : (E - E_p),   C = K I (x) I + 2 G (I - I (x) I / 3)   (the rock's lambda, mu)

Each step, at the step's strain E and with the last step's E_p, the trial S_tr = C : (E - E_p)
is returned at fixed E onto the cone f = q - alpha p <= 0 (p = -tr S / 3, compression positive;
q = sqrt(3/2 s : s), s the deviator of S):

- p_tr <= 0 (the particle is pulled open): S = 0, the cone's apex (a crack that carries no
  tension, also no shear while open);
- else q_tr > alpha p_tr: the deviator is scaled down to q = alpha p_tr at fixed p (radial
  return, non-dilatant: the plastic strain is deviatoric);
- else the trial is kept (elastic inside the cone, e.g. unloading or closing).

E_p_new = E - C^-1 : S (written as E_p_old + the removed elastic strain, which keeps float32
from cancelling E against E - E_p). A compressed open particle carries compression again from
the strain at which it opened (zero gap: E - E_p = 0 there). psi(E - E_p_new) V is the strain
energy.

Energy. The return frees V (psi(E - E_p_old) - psi(E - E_p_new)) >= 0 at fixed E. That is not
what the explicit step loses: its second half-kick already uses the returned stress, so over a
step the forces do the work of the trapezoid of the stresses before (S_n, returned) and after
(S, returned), while the energy freed at fixed E is measured from the trial. For a quadratic psi
the difference is exactly 0.5 (S_tr - S) : (E - E_n) per unit volume, E_n the last step's strain;
so a time step books

    V [psi(E - E_p_old) - psi(E - E_p_new) - 0.5 (S_tr - S) : (E - E_n)]

as damage dissipation (kernels/stress.py compute_stress_residual): on the cone V q dgamma, the
plastic work at the cone's stress; at the apex of an open particle zero. Booked at fixed E
alone, the ucs run at 2 m/s ends +5.8% out of balance and the excess halves with dt (first
order: a crushed particle that flows books its whole trial energy every step;
docs/experiments/README.md). Forces formed at a given state (GPDSolver.update_forces) book the
fixed-E part alone: no step was taken.

The cone: alpha from the residual friction coefficient mu_r (RESIDUAL_FRICTION, Byerlee 1978,
the value the pair law's shear branch uses): phi = atan(mu_r) and alpha = 6 sin phi / (3 - sin phi),
the Drucker-Prager cone through the Mohr-Coulomb compression meridian (Mohr-Coulomb and the
cone agree in triaxial compression, sigma_2 = sigma_3; elsewhere the cone is outside Mohr-Coulomb).
mu_r = 0.6: phi = 31.0 deg, alpha = 1.242. On the cone the most tensile principal stress,
p - 2 q / 3 (triaxial extension, the cone's worst case), is p (1 - 2 alpha / 3) = 0.17 p > 0:
for alpha < 3/2 the cone admits no tension (tests/test_residual_law.py checks it).

The cone is applied to the second Piola-Kirchhoff stress (the total-Lagrangian solver's stress
measure); at the small elastic strains of rock its principal values are those of the Cauchy
stress up to the particle's rotation.
"""

import math

import warp as wp

from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import RESIDUAL_FRICTION, cauchy_stress, saint_venant_kirchhoff_stress
from gpdwarp.kernels.stress import kept_law_inputs, kept_law_outputs, kept_strain_and_onset

wp.set_module_options({"enable_backward": False})


def cone_slope(friction: float = RESIDUAL_FRICTION) -> float:
    """alpha = q / p on the cone through the Mohr-Coulomb compression meridian of friction mu_r = tan phi."""
    s = math.sin(math.atan(friction))
    return 6.0 * s / (3.0 - s)


@wp.func
def residual_return(E: wp.mat33, plastic_in: wp.mat33, bulk_modulus: float, shear_modulus: float, alpha: float):
    """(S, E_p_new, psi_trial, psi_new) of the return at fixed Green-Lagrange strain E [-] from the
    plastic strain plastic_in: PK2 stress [Pa] on or inside the cone, the new plastic strain, and the
    strain energy densities [J/m^3] before and after the return."""
    eye = wp.identity(n=3, dtype=float)
    Ee = E - plastic_in
    tr = wp.trace(Ee)
    dev = Ee - (tr / 3.0) * eye
    psi_trial = 0.5 * bulk_modulus * tr * tr + shear_modulus * wp.ddot(dev, dev)
    p = -bulk_modulus * tr
    if p <= 0.0:
        # open: the apex, no stress; the whole elastic strain becomes plastic
        return wp.mat33(0.0), plastic_in + Ee, psi_trial, 0.0
    q = 2.0 * shear_modulus * wp.sqrt(1.5 * wp.ddot(dev, dev))
    dev_new = dev
    if q > alpha * p:
        dev_new = dev * (alpha * p / q)
    S = -p * eye + 2.0 * shear_modulus * dev_new
    psi_new = 0.5 * bulk_modulus * tr * tr + shear_modulus * wp.ddot(dev_new, dev_new)
    return S, plastic_in + (dev - dev_new), psi_trial, psi_new


@wp.kernel
def evaluate_residual_return(
    strain: wp.array[wp.mat33],
    plastic_in: wp.array[wp.mat33],
    bulk_modulus: float,
    shear_modulus: float,
    alpha: float,
    # outputs
    stress: wp.array[wp.mat33],
    plastic_out: wp.array[wp.mat33],
    psi_trial: wp.array[float],
    psi_new: wp.array[float],
):
    """residual_return over arrays of strain states (used by tests)."""
    i = wp.tid()
    S, Ep, a, b = residual_return(strain[i], plastic_in[i], bulk_modulus, shear_modulus, alpha)
    stress[i] = S
    plastic_out[i] = Ep
    psi_trial[i] = a
    psi_new[i] = b


# The residual law's stress pass --------------------------------------------------------------


@wp.kernel
def compute_stress_residual(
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
    bulk_modulus: float,
    shear_modulus: float,
    hb_m: float,
    hb_s: float,
    tensile_ratio: float,
    cone_slope: float,
    stepping: int,
    time: float,
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    damage_dissipation_out: wp.array[float],
    plastic_strain: wp.array[wp.mat33],
    last_strain: wp.array[wp.mat33],
    damage_counter: wp.array[wp.int32],
):
    """Stress of the residual law. Intact particles: elastic, and the Hoek-Brown check (mode as the
    phase field's). Failed ones, from the step they fail: the return onto the frictional cone at
    this step's strain from the last step's plastic strain (updated in place, as the strain of the
    last evaluation: each particle reads and writes only its own), and the energy it takes out of
    the explicit scheme booked as damage dissipation (kernels/residual.py, "Energy").

    stepping = 1 in a time step (last_strain is the previous step's strain), 0 when the forces are
    formed at a given state (update_forces): then only what the return frees at fixed strain."""
    i = wp.tid() + particle_offset
    F, E, S, d_in, E_last = kept_strain_and_onset(
        i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, particle_correction, particle_sigma_c,
        particle_breakable, displacement, interaction, damage_in, damage_time_in, lame_lambda, shear_modulus, hb_m,
        hb_s, tensile_ratio, stepping, time, deformation_gradient, damage_out, damage_time_out, last_strain,
        damage_counter)
    L = particle_correction[i]
    V = particle_volume[i]
    dissipated = damage_dissipation_in[i]
    if d_in != 0:
        Ep = plastic_strain[i]
        S_trial = saint_venant_kirchhoff_stress(E - Ep, lame_lambda, shear_modulus)
        S, plastic, psi_trial, psi_new = residual_return(E, Ep, bulk_modulus, shear_modulus, cone_slope)
        plastic_strain[i] = plastic
        dissipated += (psi_trial - psi_new - 0.5 * wp.ddot(S_trial - S, E - E_last)) * V
        strain_energy[i] = psi_new * V
    else:
        strain_energy[i] = 0.5 * wp.ddot(S, E) * V
    damage_dissipation_out[i] = dissipated
    stress[i] = cauchy_stress(F, S)
    pk1_corrected[i] = F * S * L


def launch_stress_residual(model, solver, law, state_in, state_out, time, stepping=True):
    mat = model.material
    launch_split(
        compute_stress_residual,
        model,
        solver.threads,
        inputs=[
            *kept_law_inputs(model, solver, state_in, state_out),
            mat.bulk_modulus,
            mat.shear_modulus,
            mat.hb_m,
            mat.hb_s,
            mat.tensile_strength_ratio,
            law.residual_cone_slope,
            int(stepping),
            float(time),
        ],
        outputs=[
            *kept_law_outputs(solver, state_out),
            law.residual_plastic_strain,
            law.residual_last_strain,
            solver.damage_counter,
        ],
    )
