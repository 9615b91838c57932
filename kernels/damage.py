"""Elastic-brittle damage (paper section 2.2) driven by the 3D Hoek-Brown criterion.

Damage codes, also written to every output: 0 intact, 1 failed in tension (the minimum
compression-positive principal stress was tensile when the criterion was met), 2 failed
in shear (all principal stresses compressive). Damage is irreversible: D = 1 for good.

Traction release. The interaction factor f of a failed particle falls linearly from 1 to
0 over release_time after the failure time t_f:

    f(t) = clamp(1 - (t - t_f) / release_time, 0, 1)

and while f > 0 the particle keeps its bonds with its stress scaled by f. The default
release_time is dx / c_R, the time a crack running at the Rayleigh-wave speed takes to
cross the particle: it bounds how fast damage can hop from particle to particle by c_R.
With release_time = 0 (the paper's literal law) f drops in one step, and the stress
release of one particle can fail its neighbours within a step or two through the explicit
scheme's numerical precursor (information moves one support radius, 8 c_p, per step). Over
the whole cascade of the ucs run that law is not faster than the default (0.1% -> 90% of the
damage in 9.8 us at 2 m/s both), but it fails every breakable particle (92.6% against
82.2%; docs/experiments/release_time.py, docs/fracture.md).
"""

import warp as wp

from gpdwarp.kernels.material import hoek_brown_3d_index, principal_values_descending

wp.set_module_options({"enable_backward": False})

INTACT = 0
FAILED_TENSION = 1
FAILED_SHEAR = 2


@wp.func
def interaction_factor(damage: int, damage_time: float, time: float, release_time: float):
    """f in [0, 1]: 1 intact, falling to 0 over release_time after failure."""
    if damage == 0:
        return 1.0
    if release_time <= 0.0:
        return 0.0
    return wp.clamp(1.0 - (time - damage_time) / release_time, 0.0, 1.0)


@wp.func
def failure_mode(stress: wp.mat33, sigma_c: float, hb_m: float, hb_s: float):
    """0 if the tension-positive Cauchy stress [Pa] is inside the 3D Hoek-Brown surface, else 1 or 2."""
    # tension-positive eigenvalues t0 >= t1 >= t2 become compression-positive s1 = -t2 >= s2 >= s3 = -t0
    t = principal_values_descending(stress)
    s1 = -t[2]
    s2 = -t[1]
    s3 = -t[0]
    if hoek_brown_3d_index(s1, s2, s3, sigma_c, hb_m, hb_s) < 0.0:
        return 0
    if s3 < 0.0:
        return 1
    return 2


@wp.kernel
def compute_interaction_factor(
    damage: wp.array[wp.int32],
    damage_time: wp.array[float],
    time: float,
    release_time: float,
    # outputs
    interaction: wp.array[float],
):
    """interaction[i] = f_i at `time`: read by the pair kernels instead of damage and failure time."""
    i = wp.tid()
    interaction[i] = interaction_factor(damage[i], damage_time[i], time, release_time)


def launch_interaction_factor(model, solver, state, time):
    wp.launch(
        compute_interaction_factor,
        dim=model.particle_count,
        inputs=[state.particle_damage, state.particle_damage_time, float(time), solver.release_time],
        outputs=[solver.particle_interaction],
        device=model.device,
    )


@wp.kernel
def evaluate_failure_mode(
    stress: wp.array[wp.mat33],
    sigma_c: wp.array[float],
    hb_m: float,
    hb_s: float,
    # outputs
    mode: wp.array[wp.int32],
):
    """Standalone check of failure_mode over an array of stress states (used by tests)."""
    i = wp.tid()
    mode[i] = failure_mode(stress[i], sigma_c[i], hb_m, hb_s)


@wp.kernel
def evaluate_hoek_brown_index(
    principal: wp.array[wp.vec3],
    sigma_c: float,
    hb_m: float,
    hb_s: float,
    # outputs
    index: wp.array[float],
):
    """hoek_brown_3d_index over compression-positive sorted principal stresses (used by tests)."""
    i = wp.tid()
    p = principal[i]
    index[i] = hoek_brown_3d_index(p[0], p[1], p[2], sigma_c, hb_m, hb_s)
