"""The stress of a cracked particle, as pure functions: one crack open or closed, two cracks, a granular
point, and the schedules by which a crack takes its cohesion (the fault law's material law; kernels/fault.py
runs it per particle).

Everything is in the reference frame (Green-Lagrange strain E, second Piola-Kirchhoff stress S, tension
positive), so a crack's normal n, fixed at its onset, turns with the particle and the law is objective.
S_b = C : E is the intact rock's stress, psi_b = S_b : E / 2 its energy density; with t = S_b n,
t_n = n . t and t_t = t - t_n n:

- **open** (t_n > 0): no traction across the plane, the stress along it kept,
  S_c = P S_b P - lambda / (lambda + 2 mu) t_n P, P = I - n n, psi_c = psi_b - t_n^2 / (2 (lambda + 2 mu))
  - |t_t|^2 / (2 mu): the minimum of the energy over the crack's displacement jump;
- **closed**: the normal compression carried in full, the shear t_t - mu s with s the slip strain on the
  plane (E_s = sym(n (x) s), s . n = 0, kept per particle): stick while |t_t - mu s| <= mu_r p_N, p_N = -t_n,
  else s returned so that the shear is mu_r p_N along the slip. S_c = S_b - mu (n (x) s + s (x) n),
  psi_c = psi_b - t_t . s + mu |s|^2 / 2. While open, s follows the free jump (s = t_t / mu), so a crack
  that closes again sticks where it closed;
- **degraded**: S = g S_b + (1 - g) S_c, g = 1 - d: g = 0 is a closed frictional fault, no more, no less.

A second crack (Fei and Choo 2021's kinematics): the rock's stress at the strain less both jumps,
S = C : (E - sym(n1 (x) a1) - sym(n2 (x) a2)), each jump an open crack's free jump or a closed one's slip,
found by block Gauss-Seidel (TWO_CRACK_SWEEPS, each crack against the other's jump; for open cracks the
minimum of the energy over both jumps, reached geometrically). A granular point carries only its
compressive pressure, K tr(E) I for tr(E) < 0. A stage (one crack -> two, two -> granular) releases
linearly from the state it leaves to the one it goes onto, S = g S_leave + (1 - g) S_onto, and only where
the latter holds no more energy (stage_release).

**Schedules.** Linear (`release_damage`): d from 0 to 1 over the release time tau_c after onset, no fracture
energy. The crack band (`band_damage`, Bazant and Oh 1983): the traction across a tensile crack falls
linearly with its opening, t = f (1 - w / w_c), w_c = 2 G_I / f, the opening smeared over a band of one
particle (h = dx), so each band particle spends G_I per crack area whatever dx is.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

STAGE_ONE_CRACK = wp.constant(0)
STAGE_TWO_CRACKS = wp.constant(1)
STAGE_GRANULAR = wp.constant(2)
# Gauss-Seidel sweeps of the two cracks' jumps (a factor of about nu / (1 - nu) = 0.3 a sweep)
TWO_CRACK_SWEEPS = 12
# the crack band's width in dx: one particle
BAND_WIDTH_RATIO = 1.0


@wp.func
def crack_stress(Sb: wp.mat33, psi_b: float, n: wp.vec3, slip: wp.vec3, lame_lambda: float, shear_modulus: float,
                 friction: float, slide: int):
    """(S_c, psi_c, slip_new, open) of the crack part at the intact stress Sb [Pa] and energy density psi_b
    [J/m^3], normal n and slip strain `slip` (module docstring); slide = 0 keeps the slip (no return)."""
    t = Sb * n
    tn = wp.dot(t, n)
    tt = t - tn * n
    eye = wp.identity(n=3, dtype=float)
    if tn > 0.0:
        cn = lame_lambda + 2.0 * shear_modulus
        P = eye - wp.outer(n, n)
        Sc = P * Sb * P - (lame_lambda / cn * tn) * P
        psi_c = psi_b - 0.5 * tn * tn / cn - 0.5 * wp.dot(tt, tt) / shear_modulus
        return Sc, psi_c, tt / shear_modulus, 1
    s = slip
    if slide != 0:
        s = returned_slip(tt, tn, s, shear_modulus, friction)
    Sc = Sb - shear_modulus * (wp.outer(n, s) + wp.outer(s, n))
    psi_c = psi_b - wp.dot(tt, s) + 0.5 * shear_modulus * wp.dot(s, s)
    return Sc, psi_c, s, 0


@wp.func
def returned_slip(tt: wp.vec3, tn: float, s: wp.vec3, shear_modulus: float, friction: float):
    """The slip of a closed crack returned onto Coulomb's cap: |t_t - mu s| <= mu_r (-t_n)."""
    tau = tt - shear_modulus * s
    size = wp.length(tau)
    cap = friction * (-tn)
    if size > cap:
        return s + ((size - cap) / (shear_modulus * size)) * tau
    return s


@wp.func
def fault_stress(Sb: wp.mat33, psi_b: float, g: float, n: wp.vec3, slip: wp.vec3, lame_lambda: float,
                 shear_modulus: float, friction: float, slide: int):
    """(S, psi, slip_new, open) of a cracked particle: g S_b + (1 - g) S_c and its energy density."""
    Sc, psi_c, s, is_open = crack_stress(Sb, psi_b, n, slip, lame_lambda, shear_modulus, friction, slide)
    return g * Sb + (1.0 - g) * Sc, g * psi_b + (1.0 - g) * psi_c, s, is_open


@wp.func
def jump_stress(n: wp.vec3, a: wp.vec3, lame_lambda: float, shear_modulus: float):
    """C : sym(n (x) a) [Pa]: the stress a crack jump a (a strain vector on the plane of normal n) takes out."""
    return (lame_lambda * wp.dot(n, a)) * wp.identity(n=3, dtype=float) + shear_modulus * (wp.outer(n, a)
                                                                                          + wp.outer(a, n))


@wp.func
def crack_jump(S_other: wp.mat33, n: wp.vec3, slip: wp.vec3, lame_lambda: float, shear_modulus: float,
               friction: float, slide: int):
    """(a, slip_new, open) of one crack of normal n in rock at the stress S_other (the strain less the other
    crack's jump): open (t_n > 0), the free jump a = t_t / mu + t_n / (lambda + 2 mu) n that zeroes the traction;
    closed, a = the slip, returned onto mu_r p_N where slide != 0."""
    t = S_other * n
    tn = wp.dot(t, n)
    tt = t - tn * n
    if tn > 0.0:
        return tt / shear_modulus + (tn / (lame_lambda + 2.0 * shear_modulus)) * n, tt / shear_modulus, 1
    s = slip
    if slide != 0:
        s = returned_slip(tt, tn, s, shear_modulus, friction)
    return s, s, 0


@wp.func
def two_crack_stress(Sb: wp.mat33, E: wp.mat33, n1: wp.vec3, s1: wp.vec3, n2: wp.vec3, s2: wp.vec3,
                     lame_lambda: float, shear_modulus: float, friction: float, slide: int):
    """(S, psi, s1_new, s2_new, open1, open2) of the rock with two complete cracks at the strain E (intact
    stress Sb), their slips s1, s2 held (slide = 0) or returned (slide = 1)."""
    a1 = s1
    a2 = s2
    s1n = s1
    s2n = s2
    o1 = int(0)
    o2 = int(0)
    for sweep in range(TWO_CRACK_SWEEPS):
        a1, s1n, o1 = crack_jump(Sb - jump_stress(n2, a2, lame_lambda, shear_modulus), n1, s1, lame_lambda,
                                 shear_modulus, friction, slide)
        a2, s2n, o2 = crack_jump(Sb - jump_stress(n1, a1, lame_lambda, shear_modulus), n2, s2, lame_lambda,
                                 shear_modulus, friction, slide)
    S = Sb - jump_stress(n1, a1, lame_lambda, shear_modulus) - jump_stress(n2, a2, lame_lambda, shear_modulus)
    jump = 0.5 * (wp.outer(n1, a1) + wp.outer(a1, n1) + wp.outer(n2, a2) + wp.outer(a2, n2))
    return S, 0.5 * wp.ddot(S, E - jump), s1n, s2n, o1, o2


@wp.func
def granular_stress(E: wp.mat33, lame_lambda: float, shear_modulus: float):
    """(S, psi) of a cohesionless granular point: its compressive pressure only, K tr(E) I for tr(E) < 0."""
    tr = wp.min(wp.trace(E), 0.0)
    bulk = lame_lambda + 2.0 / 3.0 * shear_modulus
    return (bulk * tr) * wp.identity(n=3, dtype=float), 0.5 * bulk * tr * tr


@wp.func
def stage_ends(stage: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, n1: wp.vec3, slip1: wp.vec3, n2: wp.vec3,
               slip1b: wp.vec3, slip2: wp.vec3, lame_lambda: float, shear_modulus: float, friction: float, slide: int):
    """(S_leave, psi_leave, S_onto, psi_onto, slip1, slip1b, slip2, open1, open2) of a particle past its first
    crack: the state its stage releases from (stage 1: the complete first crack alone, its slip slip1; stage 2:
    both cracks) and the one it releases onto (stage 1: both cracks, crack 1's slip beside crack 2 slip1b;
    stage 2: the granular point)."""
    S2, psi2, s1b, s2, o1b, o2 = two_crack_stress(Sb, E, n1, slip1b, n2, slip2, lame_lambda, shear_modulus,
                                                  friction, slide)
    if stage == STAGE_TWO_CRACKS:
        S1, psi1, s1, o1 = crack_stress(Sb, psi_b, n1, slip1, lame_lambda, shear_modulus, friction, slide)
        return S1, psi1, S2, psi2, s1, s1b, s2, o1b, o2
    Sg, psig = granular_stress(E, lame_lambda, shear_modulus)
    return S2, psi2, Sg, psig, slip1, s1b, s2, o1b, o2


@wp.func
def staged_stress(stage: int, Sb: wp.mat33, psi_b: float, E: wp.mat33, g1: float, g_stage: float, n1: wp.vec3,
                  slip1: wp.vec3, n2: wp.vec3, slip1b: wp.vec3, slip2: wp.vec3, lame_lambda: float,
                  shear_modulus: float, friction: float, slide: int):
    """(S, psi, slip1, slip1b, slip2, open1, open2) of a cracked particle at its stage: one crack (the split g1
    S_b + (1 - g1) S_c), else g_stage between the two ends of its stage (stage_ends)."""
    if stage == STAGE_ONE_CRACK:
        S, psi, s, o = fault_stress(Sb, psi_b, g1, n1, slip1, lame_lambda, shear_modulus, friction, slide)
        return S, psi, s, slip1b, slip2, o, 0
    SL, psiL, SO, psiO, s1, s1b, s2, o1, o2 = stage_ends(stage, Sb, psi_b, E, n1, slip1, n2, slip1b, slip2,
                                                         lame_lambda, shear_modulus, friction, slide)
    return g_stage * SL + (1.0 - g_stage) * SO, g_stage * psiL + (1.0 - g_stage) * psiO, s1, s1b, s2, o1, o2


@wp.func
def stage_levels(stage: int, g_first: float, stage_damage: float):
    """(g1, g_stage) staged_stress is evaluated at: one crack, its degradation g_first and 1; from the second
    stage on, the first crack complete (0) and the stage's 1 - its release."""
    if stage == STAGE_ONE_CRACK:
        return g_first, 1.0
    return 0.0, 1.0 - stage_damage


@wp.func
def stage_release(g_old: float, g_scheduled: float, psi_leave: float, psi_onto: float):
    """The stage's g this step: the scheduled release, min(g_old, g_scheduled), where the state it releases onto
    holds no more energy than the one it leaves at this strain and these slips (stage_ends), else g_old (held
    until it would free energy). psi is linear in g between the two, so the release never raises the energy."""
    if psi_onto > psi_leave:
        return g_old
    return wp.min(g_old, g_scheduled)


@wp.func
def release_damage(time: float, onset_time: float, release_time: float):
    """The linear schedule: d rising from 0 at onset to 1 after release_time [s]."""
    if release_time <= 0.0:
        return 1.0
    return wp.clamp((time - onset_time) / release_time, 0.0, 1.0)


@wp.func
def band_opening_traction(strength: float, fracture_energy: float, modulus: float, width: float):
    """T_c [Pa]: the crack-normal traction of the uncracked rock at which the band's crack has opened w_c =
    2 G / f (its traction gone). modulus is the rock's P-wave modulus lambda + 2 mu (the band is held
    laterally by its neighbours); never below the strength (a band wider than 2 E G / f^2 would snap back)."""
    w_c = 2.0 * fracture_energy / strength
    return wp.max(modulus * w_c / width, 1.0001 * strength)


@wp.func
def band_damage(peak_traction: float, strength: float, critical_traction: float):
    """d of a band crack from the largest crack-normal traction T [Pa] its uncracked rock has read: the
    crack's traction t = g T with g = 1 - d follows t = f (1 - w / w_c) with w = width (T - t) / modulus,
    so t = f (T_c - T) / (T_c - f) between T = f (d = 0) and T = T_c (d = 1). d never falls as T falls
    (the crack unloads along its secant)."""
    if peak_traction <= strength:
        return 0.0
    if peak_traction >= critical_traction:
        return 1.0
    t = strength * (critical_traction - peak_traction) / (critical_traction - strength)
    return 1.0 - t / peak_traction

