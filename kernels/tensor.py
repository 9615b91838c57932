"""The tensor damage law (`damage_law = tensor`): damage along positive principal strains, compression kept.

After Spheral's TensorDamageModel (LLNL; Benz and Asphaug 1994, Icarus 107; 1995, CPC 87; the
growth law of Grady and Kipp 1980), rebuilt for this total-Lagrangian solver; no code copied.

Trigger. A particle starts to damage when it meets its 3D Hoek-Brown criterion
(kernels/damage.py failure_mode, on its undamaged stress); mode and time are recorded as under
the other laws. This replaces Spheral's Weibull flaw activation strains: the per-particle Weibull
strength sigma_c stays the trigger, and from the trigger on every flaw of the particle counts as
active (n_active / n_flaws = 1 in Spheral's rate).

State. A symmetric damage tensor D per particle, eigenvalues in [0, 1], zero while intact. It is
held in the reference frame, as the Green-Lagrange strain E and the second Piola-Kirchhoff stress
S of this solver are: D is therefore objective under any rigid rotation without the spin term an
updated-Lagrangian code (Spheral) needs.

Growth (damage_growth). Each step, for every principal direction n of E with a positive
(tensile) principal strain, the damage along it, d = n . D . n, grows as Benz and Asphaug's
d(d^(1/3))/dt = c_g / R_s:

    d_new = min(1, (d^(1/3) + c_g dt / R_s)^3),   D += (d_new - d) n (x) n

then D's eigenvalues are clamped to [0, 1]. c_g = CRACK_GROWTH_MULTIPLIER c_p with
CRACK_GROWTH_MULTIPLIER = 0.4 (Spheral's default crackGrowthMultiplier, the 0.4 of Benz and
Asphaug after Lawn and Wilshaw's terminal crack speed), c_p the longitudinal wave speed (Spheral
uses its longitudinal sound speed); R_s = the kernel's support radius 2 h = 2.4 dx (Spheral:
kernelExtent x h). A particle goes from d = 0 to 1 along a direction in R_s / c_g = 3.3 us at
dx = 2 mm (20 steps); d never decreases.

Damaged stress (tensor_stress). Each eigenvector n_k of D (eigenvalue d_k) carries a smeared
crack that opens normal to itself with an opening strain w_k >= 0 (it cannot close past zero:
compression across it is carried in full) in series with the intact rock; its stiffness is
K_k = C_n (1 - d_k) / d_k, C_n = lambda + 2 mu, so that in uniaxial strain along n_k the tensile
stress is (1 - d_k) C_n e exactly (springs in series), zero at d_k = 1. The energy

    psi(E; D) = min over w >= 0 of  psi_0(E - sum_k w_k n_k (x) n_k) + 1/2 sum_k K_k w_k^2

(psi_0 the Saint Venant-Kirchhoff energy) is solved exactly: a strictly convex quadratic in three
unknowns with bounds, minimised over the 2^3 sets of open cracks. S = dpsi/dE at fixed D is
C : (E - W), W = sum_k w_k n_k (x) n_k (the envelope theorem), so the stress is the derivative of
the energy; psi >= 0 and psi <= psi_0. A fully damaged direction carries no tension and no
Poisson coupling across it, compression across a closed crack is the intact rock's, and the shear
on the crack plane is kept (mode I cracks only; Spheral also degrades the deviator).

Crack frame. Where D has equal eigenvalues (D = d I, or two lateral directions damaged alike, as
the growth makes them under uniaxial compression) its eigenvectors are not unique, and openings
along an arbitrary basis of that eigenspace would make the energy depend on the eigen-solver's
choice. The frame is therefore taken from D + FRAME_STRAIN_WEIGHT E / |E|: D's eigenvectors where
its eigenvalues differ by more than about 1e-4, the strain's principal directions within an
eigenspace of equal damage (for an isotropic energy the openings are then coaxial with the strain
there, which is where the energy is least over the choices of basis, so the stress stays its
derivative to first order); the damages d_k = n_k . D . n_k. Where the gap is comparable to
1e-4 the frame is a blend and the stress is the derivative of the energy only approximately.

Energy. Damage growth at fixed strain frees psi(E; D_old) - psi(E; D_new). As for the residual
law (kernels/residual.py, "Energy"), the explicit step's second half-kick already uses the new
stress, so the step books

    V [psi(E; D_old) - psi(E; D_new) - 0.5 (S(E; D_old) - S(E; D_new)) : (E - E_n)]

(E_n the last step's strain; exact for an energy quadratic at fixed D) as damage dissipation
(kernels/stress.py compute_stress_tensor).
"""

import warp as wp

from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import cauchy_stress
from gpdwarp.kernels.stress import kept_law_inputs, kept_law_outputs, kept_strain_and_onset

wp.set_module_options({"enable_backward": False})

# c_g / c_p: Spheral's crackGrowthMultiplier default, Benz and Asphaug (1994)
CRACK_GROWTH_MULTIPLIER = 0.4
# the strain's weight in the crack frame, against damage eigenvalues of order 1 (tensor_stress)
FRAME_STRAIN_WEIGHT = 1.0e-4
# a direction counts as cracked through (broken pairs, fragments) from this damage on (the phase field's)
CRACK_DAMAGE = 0.95


@wp.func
def elastic_energy_and_stress(E: wp.mat33, lame_lambda: float, shear_modulus: float):
    tr = wp.trace(E)
    S = lame_lambda * tr * wp.identity(n=3, dtype=float) + 2.0 * shear_modulus * E
    return 0.5 * wp.ddot(S, E), S


@wp.func
def tensor_stress(E: wp.mat33, D: wp.mat33, lame_lambda: float, shear_modulus: float):
    """(S, psi) of the damaged rock at the Green-Lagrange strain E [-] and damage D: PK2 stress [Pa]
    and strain energy density [J/m^3], the minimum over the crack openings (module docstring)."""
    psi0, S0 = elastic_energy_and_stress(E, lame_lambda, shear_modulus)
    # the crack frame: D's eigenvectors; within an eigenspace of equal damage those of the strain
    # (a perturbation of FRAME_STRAIN_WEIGHT of D's scale picks them; module docstring)
    Q, d_frame = wp.eig3(D + (FRAME_STRAIN_WEIGHT / (wp.sqrt(wp.ddot(E, E)) + 1.0e-30)) * E)
    d = wp.vec3(0.0)
    for k in range(3):
        n = wp.vec3(Q[0, k], Q[1, k], Q[2, k])
        d[k] = wp.dot(n, D * n)
    cn = lame_lambda + 2.0 * shear_modulus
    # normal stresses at fixed E across the three crack planes
    s = wp.vec3(0.0)
    for k in range(3):
        n = wp.vec3(Q[0, k], Q[1, k], Q[2, k])
        s[k] = wp.dot(n, S0 * n)
    best = psi0
    w_best = wp.vec3(0.0)
    for mask in range(1, 8):
        A = wp.identity(n=3, dtype=float)
        b = wp.vec3(0.0)
        usable = int(1)
        for k in range(3):
            if ((mask >> k) & 1) == 1:
                dk = wp.clamp(d[k], 0.0, 1.0)
                if dk <= 0.0 or s[k] <= 0.0:
                    usable = 0  # no crack there, or one that a lone opening would close: w_k = 0
                for l in range(3):
                    m_kl = lame_lambda
                    if k == l:
                        m_kl = cn
                    A[k, l] = dk * m_kl
                A[k, k] = A[k, k] + (1.0 - dk) * cn
                b[k] = dk * s[k]
        if usable == 1:
            w = wp.inverse(A) * b
            feasible = int(1)
            for k in range(3):
                if w[k] < 0.0:
                    feasible = 0
            if feasible == 1:
                # psi(w) = psi0 - s.w + 1/2 w.M.w + 1/2 sum K_k w_k^2, M = lambda 1 1^T + 2 mu I
                tw = w[0] + w[1] + w[2]
                value = psi0 - wp.dot(s, w) + 0.5 * (lame_lambda * tw * tw + 2.0 * shear_modulus * wp.dot(w, w))
                for k in range(3):
                    dk = wp.clamp(d[k], 0.0, 1.0)
                    if w[k] > 0.0 and dk < 1.0:
                        value += 0.5 * cn * (1.0 - dk) / dk * w[k] * w[k]
                if value < best:
                    best = value
                    w_best = w
    W = wp.mat33(0.0)
    for k in range(3):
        n = wp.vec3(Q[0, k], Q[1, k], Q[2, k])
        W += w_best[k] * wp.outer(n, n)
    tr = wp.trace(W)
    S = S0 - (lame_lambda * tr * wp.identity(n=3, dtype=float) + 2.0 * shear_modulus * W)
    return S, wp.max(best, 0.0)


@wp.func
def damage_growth(D: wp.mat33, E: wp.mat33, increment: float):
    """D after one step of growth along E's tensile principal directions; increment = c_g dt / R_s,
    the step's growth of d^(1/3) [-]."""
    Q, e = wp.eig3(E)
    Dn = D
    for k in range(3):
        if e[k] > 0.0:
            n = wp.vec3(Q[0, k], Q[1, k], Q[2, k])
            d0 = wp.clamp(wp.dot(n, Dn * n), 0.0, 1.0)
            r = wp.pow(d0, 1.0 / 3.0) + increment
            d1 = wp.min(1.0, r * r * r)
            Dn += (d1 - d0) * wp.outer(n, n)
    # eigenvalues into [0, 1]
    Dn = 0.5 * (Dn + wp.transpose(Dn))
    P, lam = wp.eig3(Dn)
    out = wp.mat33(0.0)
    for k in range(3):
        n = wp.vec3(P[0, k], P[1, k], P[2, k])
        out += wp.clamp(lam[k], 0.0, 1.0) * wp.outer(n, n)
    return out


@wp.kernel
def evaluate_tensor_stress(
    strain: wp.array[wp.mat33],
    damage: wp.array[wp.mat33],
    lame_lambda: float,
    shear_modulus: float,
    # outputs
    stress: wp.array[wp.mat33],
    energy: wp.array[float],
):
    """tensor_stress over arrays of strain and damage states (used by tests)."""
    i = wp.tid()
    S, psi = tensor_stress(strain[i], damage[i], lame_lambda, shear_modulus)
    stress[i] = S
    energy[i] = psi


@wp.kernel
def evaluate_damage_growth(
    damage: wp.array[wp.mat33],
    strain: wp.array[wp.mat33],
    increment: float,
    # outputs
    damage_out: wp.array[wp.mat33],
):
    """damage_growth over arrays (used by tests)."""
    i = wp.tid()
    damage_out[i] = damage_growth(damage[i], strain[i], increment)


# The tensor law's stress pass ----------------------------------------------------------------


@wp.kernel
def compute_stress_tensor(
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
    tensile_ratio: float,
    growth_increment: float,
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
    tensor_damage: wp.array[wp.mat33],
    last_strain: wp.array[wp.mat33],
    damage_counter: wp.array[wp.int32],
):
    """Stress of the tensor damage law. Intact particles: elastic, and the Hoek-Brown check (mode as
    the phase field's). Damaged ones, from the step they fail: the damage tensor grows along this
    step's tensile principal strains (growth_increment = c_g dt / R_s; updated in place, each
    particle reads and writes only its own), the stress is that of the degraded energy, and the
    energy the growth takes out of the explicit step is booked as damage dissipation
    (kernels/tensor.py, "Energy").

    stepping = 1 in a time step; 0 when the forces are formed at a given state (update_forces):
    then the damage does not grow and nothing is booked."""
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
        D_old = tensor_damage[i]
        S_old, psi_old = tensor_stress(E, D_old, lame_lambda, shear_modulus)
        S = S_old
        psi = psi_old
        if stepping != 0:
            D_new = damage_growth(D_old, E, growth_increment)
            tensor_damage[i] = D_new
            S, psi = tensor_stress(E, D_new, lame_lambda, shear_modulus)
            dissipated += (psi_old - psi - 0.5 * wp.ddot(S_old - S, E - E_last)) * V
        strain_energy[i] = psi * V
    else:
        strain_energy[i] = 0.5 * wp.ddot(S, E) * V
    damage_dissipation_out[i] = dissipated
    stress[i] = cauchy_stress(F, S)
    pk1_corrected[i] = F * S * L


def launch_stress_tensor(model, solver, law, state_in, state_out, time, dt, stepping=True):
    mat = model.material
    launch_split(
        compute_stress_tensor,
        model,
        solver.threads,
        inputs=[
            *kept_law_inputs(model, solver, state_in, state_out),
            mat.shear_modulus,
            mat.hb_m,
            mat.hb_s,
            mat.tensile_strength_ratio,
            float(law.tensor_growth_rate * dt),
            int(stepping),
            float(time),
        ],
        outputs=[
            *kept_law_outputs(solver, state_out),
            law.tensor_damage,
            law.tensor_last_strain,
            solver.damage_counter,
        ],
    )
