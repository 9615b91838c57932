"""The fault law's passes (`damage_law = fault`; gpdwarp/core/laws/fault.py): a crack plane per particle that,
once its cohesion is spent, is a closed frictional fault (after Fei and Choo 2020, CMAME 369, 113265, and
2021, CMAME 376, 113655). The stress of a cracked particle is kernels/crack_stress.py's; this file runs it.

compute_stress_fault takes each particle through its stages, in this order:

1. **Strain** (`read_strain`): F = I + grad u over the bonded pairs, E = (F^T F - I) / 2 less the particle's
   re-form offset E_0 (step 6), S_b = C : (E - E_0).
2. **Onset, mode and plane** (`crack_onset`): an intact breakable particle meeting its 3D Hoek-Brown
   criterion gets a crack normal n for good. Tensile (n along the most tensile principal direction) in
   Griffith's (1924) regime of a crack under compression, s3 < 0 and s1 + 3 s3 <= 0 (s1 >= s2 >= s3
   compression positive), and under `mode_rule = strength` also where the tension -s3 at failure reaches the
   particle's uniaxial tensile strength (the criterion met on its tension-test part: the 3D Hoek-Brown
   surface carries a tension of at least sigma_t for s1 up to about 12 sigma_t, as along a Brazilian disc's
   loaded diameter under flat platens, where Griffith's rule alone cracks most of it in shear; the ucs
   prism's failures before its peak reach it at 0-7%: docs/fracture.md, "The mode in tension"). Else
   shear: n in the plane of the largest and least principal directions at 90 deg - beta from sigma_1,
   beta = 45 deg - phi_r / 2 Coulomb's plane of the crack's own sliding friction (tan phi_r = mu_r, the
   rock's residual friction), of the two conjugate planes the one that
   continues the damaged neighbours'. A tensile band crack cuts its neighbours' pairs across it from its
   onset (kernels/correction.py), so they read its displacement and not the opening across it.
3. **Friction** (`friction_stage`): each crack's slip returned at the old degradation; at fixed E the
   return lowers psi (a return onto a convex set at fixed normal traction); its work is the ledger's
   friction term.
4. **Release or band** (`release_stage`): the first crack's d rises, linearly over tau_c = dx / c_R or
   (release = band, tensile cracks) by its opening; a later stage's g by its schedule. At the new slips.
   A band crack still softening whose particle's stress meets the criterion again on a plane off its own
   (`overtake_band`) completes linearly over tau_c from its damage then, and goes on as a complete crack
   (step 5): a partly softened crack must not carry whatever stress its plane does not cut (the multiple
   fixed crack's threshold angle, de Borst and Nauta 1985; SECOND_CRACK_MIN_COS).
5. **Second crack or granular point** (`next_failure`): a complete stage whose stress meets the criterion
   again takes a second crack on another plane (stage 1), then becomes a granular point (stage 2). A
   complete open tensile first crack is instead released (`release_crack`): its stress along the plane
   dissipated, from the step's end out of every sum (`apply_releases`), its neighbours' pairs across it
   cut and their corrections re-formed (FaultLaw.end_step).
6. **Outputs**: the Cauchy stress, A = F S L, V psi; the re-forming energy of a re-formed particle at fixed
   displacement against its energy before (`reform_energy`). A re-form never raises a particle's energy:
   where it would (the pairs left span the neighbourhood badly, the correction clamped) the particle keeps
   the strain it read before, E_0 taking the jump (a Green-Lagrange offset, so the law stays objective and
   the forces stay the energy's).

**Energy.** Per step, at the step's E and from the last step's crack state: first the slip return at the
old d, then the new d at the new slips. Each frees energy at fixed E; the explicit step's second half-kick
already uses the new stress, so each books V [psi_before - psi_after - (S_before - S_after) : (E - E_n) / 2],
E_n the last step's strain: friction into `friction_work`, the rest into the damage dissipation.
"""

import warp as wp

from gpdwarp.kernels.crack_stress import (STAGE_GRANULAR, STAGE_ONE_CRACK, band_damage,
                                          band_opening_traction, release_damage, stage_ends, stage_levels,
                                          stage_release, staged_stress)
from gpdwarp.kernels.facets import facet_score, oriented_normal, principal_axes
from gpdwarp.kernels.launch import launch_split
from gpdwarp.kernels.material import cauchy_stress, failure_mode, saint_venant_kirchhoff_stress
from gpdwarp.kernels.stress import bonded_gradient_sum, kept_law_inputs, kept_law_outputs, strain_and_stress

wp.set_module_options({"enable_backward": False})

# modes written to the state's damage code
FAULT_TENSILE = wp.constant(1)
FAULT_SHEAR = wp.constant(2)
# relative margin on Griffith's regime boundary for float32 principal stresses: 100 ulp of the stress scale
GRIFFITH_BOUNDARY_ROUNDING = wp.constant(1.0e-5)
# a second crack within this angle of the first is the first (its normal is turned away to it)
SECOND_CRACK_MIN_COS = 0.866


@wp.struct
class FaultRock:
    """What a stress pass reads of the rock and the law: elasticity [Pa], the criterion's m and s, the
    uniaxial tensile strength over sigma_c, the crack friction mu_r and its plane's angle beta [rad], G_I
    [J/m^2], the band's width [m], the release time [s], and whether tensile cracks soften as a band."""
    lame_lambda: float
    shear_modulus: float
    hb_m: float
    hb_s: float
    tensile_ratio: float
    friction: float
    plane_angle: float
    fracture_energy: float
    band_width: float
    release_time: float
    band: int
    strength_mode: int


@wp.struct
class Cracks:
    """Each particle's crack state (FaultLaw's arrays, reference frame): the first crack's normal, slip
    strain, damage and opening; the stage (0 one crack, 1 two, 2 granular), its onset [s] and release, the
    second normal, crack 1's slip beside crack 2 and crack 2's slip and opening; a band crack's strength and
    the largest crack-normal tension its rock has read [Pa]; the friction work [J] and the last step's strain;
    the re-form offset, whether released, and around a re-form the energy [J] and strain before it; a flag,
    1 once a crack was released or a band crack begun since the last re-form; and whether a band crack was
    overtaken (its completion then linear from stage_time, step 4)."""
    normal: wp.array[wp.vec3]
    slip: wp.array[wp.vec3]
    damage: wp.array[float]
    open: wp.array[wp.int32]
    stage: wp.array[wp.int32]
    stage_time: wp.array[float]
    stage_damage: wp.array[float]
    normal2: wp.array[wp.vec3]
    slip1b: wp.array[wp.vec3]
    slip2: wp.array[wp.vec3]
    open2: wp.array[wp.int32]
    strength: wp.array[float]
    peak_tension: wp.array[float]
    friction_work: wp.array[float]
    last_strain: wp.array[wp.mat33]
    strain_offset: wp.array[wp.mat33]
    released: wp.array[wp.int32]
    energy_before: wp.array[float]
    strain_before: wp.array[wp.mat33]
    reform_pending: wp.array[wp.int32]
    overtaken: wp.array[wp.int32]


@wp.func
def fault_plane(i: int, S: wp.mat33, plane_angle: float, tensile_strength: float,
                neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                damage: wp.array[wp.int32], normal: wp.array[wp.vec3]):
    """(mode, n) of particle i failing at the tension-positive stress S [Pa] (module docstring, step 2), its
    uniaxial tensile strength tensile_strength [Pa] (0: Griffith's rule alone)."""
    t_max, t_min, axis_max, axis_min = principal_axes(S)
    # compression positive: s1 = -t_min, s3 = -t_max. On the boundary s1 + 3 s3 = 0 Griffith's critical crack
    # lies along sigma_1 (cos 2 psi = (s1 - s3) / (2 (s1 + s3)) = 1): tensile. The Brazilian disc's centre sits
    # on it, and the float32 rounding of the principal stresses must not move it off (without the margin 743 of
    # 2000 random orientations of that state cracked in shear: tests/test_fault_law.py).
    if t_max > 0.0 and -t_min - 3.0 * t_max <= GRIFFITH_BOUNDARY_ROUNDING * (3.0 * t_max - t_min):
        return FAULT_TENSILE, oriented_normal(axis_max)
    # mode_rule = strength: the criterion met at a tension of at least the particle's uniaxial tensile strength
    # (tensile_strength > 0; 0 under Griffith's rule alone), the tension-test part of the 3D Hoek-Brown surface,
    # whatever sigma_1 is (module docstring, step 2)
    if tensile_strength > 0.0 and t_max >= tensile_strength:
        return FAULT_TENSILE, oriented_normal(axis_max)
    theta = 0.5 * wp.pi - plane_angle
    a = wp.cos(theta) * axis_min
    b = wp.sin(theta) * axis_max
    n_plus = oriented_normal(a + b)
    n_minus = oriented_normal(a - b)
    s_plus = facet_score(i, n_plus, neighbour_offsets, neighbour_indices, damage, normal)
    s_minus = facet_score(i, n_minus, neighbour_offsets, neighbour_indices, damage, normal)
    n = n_minus
    if s_plus > s_minus or (s_plus == s_minus and wp.randi(wp.rand_init(20261219, i)) % 2 == 0):
        n = n_plus
    return FAULT_SHEAR, n


@wp.func
def rule_strength(rock: FaultRock, sigma_c: float):
    """The tension [Pa] from which fault_plane makes a failure tensile outside Griffith's regime: the particle's
    uniaxial tensile strength under mode_rule = strength, 0 (none) under griffith."""
    return float(rock.strength_mode) * rock.tensile_ratio * sigma_c


@wp.func
def mark_neighbourhood(i: int, neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                       particle_dirty: wp.array[wp.int32]):
    """Particle i and its neighbours flagged for a re-formed correction."""
    particle_dirty[i] = 1
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        particle_dirty[neighbour_indices[k]] = 1


@wp.func
def read_strain(i: int, h: wp.mat33, L: wp.mat33, stepping: int, rock: FaultRock, cracks: Cracks):
    """Step 1: (F, E, S_b, psi_b, E_last) of particle i at the bonded gradient sum h, E less its re-form offset;
    the last step's strain (E itself at a given state, stepping = 0) read and this one's stored."""
    grad_u = h * L
    F = wp.identity(n=3, dtype=float) + grad_u
    E, Sb = strain_and_stress(grad_u, rock.lame_lambda, rock.shear_modulus)
    E = E - cracks.strain_offset[i]
    Sb = saint_venant_kirchhoff_stress(E, rock.lame_lambda, rock.shear_modulus)
    E_last = E
    if stepping != 0:
        E_last = cracks.last_strain[i]
    cracks.last_strain[i] = E
    return F, E, Sb, 0.5 * wp.ddot(Sb, E), E_last


@wp.func
def crack_onset(i: int, F: wp.mat33, Sb: wp.mat33, sigma_c: float, time: float, rock: FaultRock, cracks: Cracks,
                neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                damage_in: wp.array[wp.int32], particle_dirty: wp.array[wp.int32], particle_cuts: wp.array[wp.int32],
                damage_counter: wp.array[wp.int32]):
    """Step 2: the mode (0: still intact) of an intact particle at this stress; a new crack's normal, and a
    tensile band crack's strength (its crack-normal tension at onset, never below the particle's tensile
    strength) and its cut of the pairs across it (re-formed at the step's end)."""
    if failure_mode(cauchy_stress(F, Sb), sigma_c, rock.hb_m, rock.hb_s) == 0:
        return 0
    mode, n = fault_plane(i, Sb, rock.plane_angle, rule_strength(rock, sigma_c), neighbour_offsets, neighbour_indices,
                          damage_in, cracks.normal)
    cracks.normal[i] = n
    cracks.slip[i] = wp.vec3(0.0)
    cracks.damage[i] = 0.0
    damage_counter[0] = 1  # a flag: see GPDSolver.damage_counter
    if rock.band != 0 and mode == FAULT_TENSILE:
        tn0 = wp.dot(Sb * n, n)
        cracks.strength[i] = wp.max(tn0, rock.tensile_ratio * sigma_c)
        cracks.peak_tension[i] = tn0
        particle_cuts[i] = 1
        mark_neighbourhood(i, neighbour_offsets, neighbour_indices, particle_dirty)
        cracks.reform_pending[0] = 1
    return mode


@wp.func
def held_crack_stress(i: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, slide: int, rock: FaultRock,
                      cracks: Cracks):
    """staged_stress of particle i at its stored crack state (its damage and stage, its slips held or
    returned): (S, psi, slip1, slip1b, slip2, open1, open2)."""
    stage = cracks.stage[i]
    g1, gs = stage_levels(stage, 1.0 - cracks.damage[i], cracks.stage_damage[i])
    return staged_stress(stage, Sb, psi_b, E, g1, gs, cracks.normal[i], cracks.slip[i], cracks.normal2[i],
                         cracks.slip1b[i], cracks.slip2[i], rock.lame_lambda, rock.shear_modulus, rock.friction, slide)


@wp.func
def friction_stage(i: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, E_last: wp.mat33, V: float, rock: FaultRock,
                   cracks: Cracks):
    """Step 3: the slips returned at the old degradation, their friction work booked; returns the stress and
    energy after it (S, psi) and the energy before it (what a re-form is booked against)."""
    S1, psi1, h1, h1b, h2, o1, p1 = held_crack_stress(i, Sb, psi_b, E, 0, rock, cracks)
    S2, psi2, s1, s1b, s2, open1, open2 = held_crack_stress(i, Sb, psi_b, E, 1, rock, cracks)
    cracks.friction_work[i] = cracks.friction_work[i] + (psi1 - psi2 - 0.5 * wp.ddot(S1 - S2, E - E_last)) * V
    cracks.slip[i] = s1
    cracks.slip1b[i] = s1b
    cracks.slip2[i] = s2
    cracks.open[i] = open1
    cracks.open2[i] = open2
    return S2, psi2, psi1


@wp.func
def release_stage(i: int, mode: int, onset: float, Sb: wp.mat33, psi_b: float, E: wp.mat33, time: float,
                  stepping: int, rock: FaultRock, cracks: Cracks):
    """Step 4, at the returned slips: the first crack's new d (the band's from the largest crack-normal tension
    its rock has read, else linear in time) or the later stage's g (stage_release); returns (S, psi, whether
    the stage is complete). Held at a given state (stepping = 0)."""
    stage = cracks.stage[i]
    n = cracks.normal[i]
    if stage == STAGE_ONE_CRACK:
        d = cracks.damage[i]
        if stepping != 0:
            if rock.band != 0 and mode == FAULT_TENSILE:
                cracks.peak_tension[i] = wp.max(cracks.peak_tension[i], wp.dot(Sb * n, n))
                f = cracks.strength[i]
                t_c = band_opening_traction(f, rock.fracture_energy, rock.lame_lambda + 2.0 * rock.shear_modulus,
                                            rock.band_width)
                d = wp.max(d, band_damage(cracks.peak_tension[i], f, t_c))
                if cracks.overtaken[i] != 0:
                    d = wp.max(d, release_damage(time, cracks.stage_time[i], rock.release_time))
            else:
                d = wp.max(d, release_damage(time, onset, rock.release_time))
        cracks.damage[i] = d
        S, psi, h1, h1b, h2, o1, o2 = staged_stress(stage, Sb, psi_b, E, 1.0 - d, 1.0, n, cracks.slip[i],
                                                    cracks.normal2[i], cracks.slip1b[i], cracks.slip2[i],
                                                    rock.lame_lambda, rock.shear_modulus, rock.friction, 0)
        return S, psi, d >= 1.0
    SL, psiL, SO, psiO, h1, h1b, h2, o1, o2 = stage_ends(stage, Sb, psi_b, E, n, cracks.slip[i], cracks.normal2[i],
                                                         cracks.slip1b[i], cracks.slip2[i], rock.lame_lambda,
                                                         rock.shear_modulus, rock.friction, 0)
    g = 1.0 - cracks.stage_damage[i]
    if stepping != 0:
        g = stage_release(g, 1.0 - release_damage(time, cracks.stage_time[i], rock.release_time), psiL, psiO)
    cracks.stage_damage[i] = 1.0 - g
    return g * SL + (1.0 - g) * SO, g * psiL + (1.0 - g) * psiO, g <= 0.0


@wp.func
def overtake_band(i: int, F: wp.mat33, S: wp.mat33, sigma_c: float, time: float, rock: FaultRock, cracks: Cracks,
                  neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                  damage_in: wp.array[wp.int32]):
    """Step 4b, a band crack still softening: where the particle's stress meets the criterion again on a plane
    off the crack's own (beyond SECOND_CRACK_MIN_COS), the crack completes linearly over the release time from
    its damage now (stage_time the schedule's virtual onset), then goes on as a complete crack (step 5). Else a
    partly softened crack would carry any stress along its plane: the NSCB's last row under the head, cracked
    along y by the waves before the ligament's crack comes, held 8.7-27 MPa across x (1.2-3.8 times its tensile
    strength) and the halves together (docs/fracture.md, "Overtaken band cracks"; the multiple fixed crack's
    threshold angle, de Borst and Nauta 1985)."""
    if cracks.overtaken[i] != 0 or failure_mode(cauchy_stress(F, S), sigma_c, rock.hb_m, rock.hb_s) == 0:
        return
    m2, n_new = fault_plane(i, S, rock.plane_angle, rule_strength(rock, sigma_c), neighbour_offsets, neighbour_indices,
                            damage_in, cracks.normal)
    if wp.abs(wp.dot(n_new, cracks.normal[i])) > SECOND_CRACK_MIN_COS:
        return
    cracks.overtaken[i] = 1
    cracks.stage_time[i] = time - cracks.damage[i] * rock.release_time


@wp.func
def next_failure(i: int, F: wp.mat33, S: wp.mat33, sigma_c: float, time: float, rock: FaultRock, cracks: Cracks,
                 neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                 damage_in: wp.array[wp.int32]):
    """Step 5: a complete stage whose stress meets the criterion again takes the next one from the next step:
    a second crack on another plane (one within SECOND_CRACK_MIN_COS of the first is turned across it), or
    the granular point."""
    stage = cracks.stage[i]
    if stage >= STAGE_GRANULAR or failure_mode(cauchy_stress(F, S), sigma_c, rock.hb_m, rock.hb_s) == 0:
        return
    cracks.stage[i] = stage + 1
    cracks.stage_time[i] = time
    cracks.stage_damage[i] = 0.0
    if stage != STAGE_ONE_CRACK:
        return
    n = cracks.normal[i]
    m2, n_new = fault_plane(i, S, rock.plane_angle, rule_strength(rock, sigma_c), neighbour_offsets, neighbour_indices,
                            damage_in, cracks.normal)
    c = wp.dot(n_new, n)
    if wp.abs(c) > SECOND_CRACK_MIN_COS:
        n_new = n_new - c * n
        if wp.length(n_new) < 1.0e-3:
            n_new = wp.cross(n, wp.vec3(0.0, 0.0, 1.0))
            if wp.length(n_new) < 1.0e-3:
                n_new = wp.cross(n, wp.vec3(1.0, 0.0, 0.0))
        n_new = wp.normalize(n_new)
    cracks.normal2[i] = n_new
    cracks.slip1b[i] = cracks.slip[i]
    cracks.slip2[i] = wp.vec3(0.0)


@wp.func
def release_crack(i: int, S: wp.mat33, psi: float, E: wp.mat33, E_last: wp.mat33, V: float, cracks: Cracks,
                  neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                  particle_dirty: wp.array[wp.int32]):
    """Step 5, a complete open tensile first crack: a free surface from now on, its stress along the plane
    dissipated (returned), out of every sum from the step's end."""
    cracks.released[i] = 1
    cracks.reform_pending[0] = 1
    mark_neighbourhood(i, neighbour_offsets, neighbour_indices, particle_dirty)
    return (psi - 0.5 * wp.ddot(S, E - E_last)) * V


@wp.kernel
def compute_stress_fault(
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
    rock: FaultRock,
    cracks: Cracks,
    stepping: int,
    time: float,
    reform_in: wp.array[float],
    # outputs
    deformation_gradient: wp.array[wp.mat33],
    stress: wp.array[wp.mat33],
    pk1_corrected: wp.array[wp.mat33],
    strain_energy: wp.array[float],
    damage_out: wp.array[wp.int32],
    damage_time_out: wp.array[float],
    damage_dissipation_out: wp.array[float],
    reform_out: wp.array[float],
    particle_dirty: wp.array[wp.int32],
    particle_cuts: wp.array[wp.int32],
    damage_counter: wp.array[wp.int32],
):
    """Stress of the fault law, particle by particle through its stages (module docstring), at this step's
    time (stepping = 1) or at a given state (stepping = 0: the slips returned at fixed strain, nothing
    released). Each particle writes only its own crack state; it reads its neighbours' normals for a new
    crack's plane only where their cracks are older than this step (damage_in)."""
    i = wp.tid() + particle_offset
    V = particle_volume[i]
    mode = damage_in[i]
    onset = damage_time_in[i]
    dissipated = damage_dissipation_in[i]
    reform = reform_in[i]
    L = particle_correction[i]
    h = bonded_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, displacement,
                            interaction, 1)
    F, E, Sb, psi_b, E_last = read_strain(i, h, L, stepping, rock, cracks)
    deformation_gradient[i] = F
    S = Sb
    psi = psi_b
    psi_reference = psi_b  # the energy at this strain and the last crack state: a re-form is booked against it
    if cracks.released[i] != 0:
        S = wp.mat33(0.0)  # traction free and out of every sum
        psi = 0.0
    else:
        if mode == 0 and particle_breakable[i] != 0:
            mode = crack_onset(i, F, Sb, particle_sigma_c[i], time, rock, cracks, neighbour_offsets,
                               neighbour_indices, damage_in, particle_dirty, particle_cuts, damage_counter)
            if mode != 0:
                onset = time
        if mode != 0:
            S2, psi2, psi_reference = friction_stage(i, Sb, psi_b, E, E_last, V, rock, cracks)
            first = cracks.stage[i] == STAGE_ONE_CRACK
            S, psi, complete = release_stage(i, mode, onset, Sb, psi_b, E, time, stepping, rock, cracks)
            dissipated += (psi2 - psi - 0.5 * wp.ddot(S2 - S, E - E_last)) * V
            if stepping != 0 and complete:
                if mode == FAULT_TENSILE and first and cracks.open[i] != 0:
                    dissipated += release_crack(i, S, psi, E, E_last, V, cracks, neighbour_offsets,
                                                neighbour_indices, particle_dirty)
                    S = wp.mat33(0.0)
                    psi = 0.0
                else:
                    next_failure(i, F, S, particle_sigma_c[i], time, rock, cracks, neighbour_offsets,
                                 neighbour_indices, damage_in)
            elif stepping != 0 and first and mode == FAULT_TENSILE and rock.band != 0:
                overtake_band(i, F, S, particle_sigma_c[i], time, rock, cracks, neighbour_offsets, neighbour_indices,
                              damage_in)
        if cracks.energy_before[i] >= 0.0:
            # the correction was re-formed (a neighbour released, FaultLaw.end_step): the change at fixed displacement
            reform = reform + psi_reference * V - cracks.energy_before[i]
    damage_out[i] = mode
    damage_time_out[i] = onset
    damage_dissipation_out[i] = dissipated
    reform_out[i] = reform
    stress[i] = cauchy_stress(F, S)
    pk1_corrected[i] = F * S * L
    strain_energy[i] = psi * V


def fault_rock(model, law) -> FaultRock:
    """The FaultRock of a model's material and a FaultLaw's settings."""
    mat = model.material
    rock = FaultRock()
    rock.lame_lambda = mat.lame_lambda
    rock.shear_modulus = mat.shear_modulus
    rock.hb_m = mat.hb_m
    rock.hb_s = mat.hb_s
    rock.tensile_ratio = mat.tensile_strength_ratio
    rock.friction = law.friction
    rock.plane_angle = law.plane_angle
    rock.fracture_energy = mat.fracture_energy
    rock.band_width = law.band_width * model.dx
    rock.release_time = law.release_time
    rock.band = int(law.band)
    rock.strength_mode = int(law.mode_rule == "strength")
    return rock


def fault_cracks(law) -> Cracks:
    """The Cracks view of a FaultLaw's arrays (the same arrays: a checkpoint's restore assigns into them)."""
    cracks = Cracks()
    for name in Cracks.vars:
        setattr(cracks, name, getattr(law, CRACK_ARRAYS.get(name, "fault_" + name)))
    return cracks


# Cracks' fields whose FaultLaw array is not named fault_<field> (checkpoints keep the law's names)
CRACK_ARRAYS = {"strength": "fault_threshold", "peak_tension": "fault_driving", "friction_work": "friction_work",
                "energy_before": "energy_before_reform", "strain_before": "strain_before_reform",
                "reform_pending": "fault_reform_pending"}


def launch_stress_fault(model, solver, law, state_in, state_out, time, stepping=True):
    launch_split(
        compute_stress_fault,
        model,
        solver.threads,
        inputs=[*kept_law_inputs(model, solver, state_in, state_out), law.rock, law.cracks, int(stepping),
                float(time), state_in.particle_reform_energy],
        outputs=[*kept_law_outputs(solver, state_out), state_out.particle_reform_energy, solver.particle_dirty,
                 solver.particle_cuts, solver.damage_counter],
    )


@wp.kernel
def reform_energy(
    particle_offset: int,
    neighbour_offsets: wp.array[wp.int32],
    neighbour_indices: wp.array[wp.int32],
    pair_gradient: wp.array[wp.vec3],
    pair_broken: wp.array[wp.uint8],
    particle_volume: wp.array[float],
    particle_correction: wp.array[wp.mat33],
    displacement: wp.array[wp.vec3],
    interaction: wp.array[float],
    particle_dirty: wp.array[wp.int32],
    damage: wp.array[wp.int32],
    rock: FaultRock,
    cracks: Cracks,
    after: int,
):
    """Around a re-form, at the state's displacement and the last crack state. Before it (after = 0): V psi of
    each particle whose correction is about to be re-formed, with the last step's pairs, interaction factors
    and correction (the stress pass's psi before its slip return and release), and the strain it reads; -1
    elsewhere (compute_stress_fault books the difference to the re-formed value as re-forming energy). After
    it (after = 1): a particle whose re-formed correction would raise its energy keeps the strain it read
    before, its offset taking the jump."""
    i = wp.tid() + particle_offset
    if after == 0:
        cracks.energy_before[i] = -1.0
        if particle_dirty[i] == 0 or cracks.released[i] != 0:
            return
    elif cracks.energy_before[i] < 0.0:
        return
    if interaction[i] <= 0.0:
        return
    h = bonded_gradient_sum(i, neighbour_offsets, neighbour_indices, pair_gradient, pair_broken, displacement,
                            interaction, 1)
    E, Sb = strain_and_stress(h * particle_correction[i], rock.lame_lambda, rock.shear_modulus)
    E = E - cracks.strain_offset[i]
    Sb = saint_venant_kirchhoff_stress(E, rock.lame_lambda, rock.shear_modulus)
    psi = 0.5 * wp.ddot(Sb, E)
    if damage[i] != 0:
        S1, psi1, h1, h1b, h2, o1, p1 = held_crack_stress(i, Sb, psi, E, 0, rock, cracks)
        psi = psi1
    if after == 0:
        cracks.energy_before[i] = psi * particle_volume[i]
        cracks.strain_before[i] = E
    elif psi * particle_volume[i] > cracks.energy_before[i]:
        cracks.strain_offset[i] = cracks.strain_offset[i] + (E - cracks.strain_before[i])


def launch_reform_energy(model, solver, law, state_in, state_out, after: bool):
    """reform_energy before (after = False) or after the re-form, at state_out's displacement, the crack state
    of state_in's damage codes."""
    launch_split(
        reform_energy,
        model,
        solver.threads,
        inputs=[model.neighbour_offsets, model.neighbour_indices, model.pair_gradient, solver.pair_broken,
                model.particle_volume, solver.particle_correction, state_out.particle_displacement,
                solver.particle_interaction, solver.particle_dirty, state_in.particle_damage, law.rock, law.cracks,
                int(after)],
        outputs=[],
    )


@wp.kernel
def add_forces_scaled(part: wp.array[wp.vec3], scale: float, force: wp.array[wp.vec3]):
    """force += scale part: the continuum's forces taken out (-1) and put back re-evaluated (+1), the
    others (contacts, bar ends) kept."""
    i = wp.tid()
    force[i] = force[i] + scale * part[i]


@wp.kernel
def apply_releases(released: wp.array[wp.int32], interaction: wp.array[float]):
    """The released particles' interaction factor 0 (out of every sum), the others' 1."""
    i = wp.tid()
    interaction[i] = wp.where(released[i] != 0, 0.0, 1.0)


def launch_releases(model, solver, law, state_in, state_out):
    """Before a re-form: the energy of the particles about to be re-formed, then the releases into the
    interaction factors (kernels/correction.py re-forms after)."""
    launch_reform_energy(model, solver, law, state_in, state_out, after=False)
    wp.launch(apply_releases, dim=model.particle_count, inputs=[law.fault_released],
              outputs=[solver.particle_interaction], device=model.device)
