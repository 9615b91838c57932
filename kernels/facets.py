"""Crack planes through particles, and pairs resolved on them: geometry shared by the laws and the forces.

A law that gives a failed particle a crack plane (the pair law, kernels/pairs.py) orients it with
these functions (a normal's sign convention, principal axes, the Coulomb plane of the Hoek-Brown
tangent, how well a plane continues its neighbours' planes, whether a pair's reference segment
crosses a facet disc). A law whose cut pairs enter the sums through per-pair weights on their facet
(`DamageLaw.weighted_pairs`) has the force kernel (kernels/forces.py) apply the same effective
relative displacement as its stress pass: `effective_relative_displacement` and its transpose
`effective_force`.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

NO_FACET = 2147483647  # int32 max: "no facet", and atomic_min picks the lowest facet index

@wp.func
def oriented_normal(n: wp.vec3):
    """n with its largest-magnitude component positive: one orientation per plane, any device."""
    a = wp.abs(n)
    if a[0] >= a[1] and a[0] >= a[2]:
        if n[0] < 0.0:
            return -n
        return n
    if a[1] >= a[2]:
        if n[1] < 0.0:
            return -n
        return n
    if n[2] < 0.0:
        return -n
    return n


@wp.func
def principal_axes(sym: wp.mat33):
    """(t_max, t_min, axis of t_max, axis of t_min) of a symmetric tension-positive tensor."""
    Q, d = wp.eig3(sym)
    imax = int(0)
    imin = int(0)
    for c in range(1, 3):
        if d[c] > d[imax]:
            imax = c
        if d[c] < d[imin]:
            imin = c
    if imax == imin:
        imin = (imax + 1) % 3
    return d[imax], d[imin], wp.vec3(Q[0, imax], Q[1, imax], Q[2, imax]), wp.vec3(Q[0, imin], Q[1, imin], Q[2, imin])


@wp.func
def coulomb_angle(s3: float, sigma_c: float, hb_m: float, hb_s: float):
    """theta = 45 deg + phi / 2 [rad], phi the friction angle of the Hoek-Brown tangent at the
    compression-positive minor stress s3: k = d s1 / d s3 = 1 + m sigma_c / (2 sqrt(m sigma_c s3
    + s sigma_c^2)), sin phi = (k - 1) / (k + 1)."""
    root = wp.sqrt(wp.max(hb_m * s3 / sigma_c + hb_s, 1.0e-6))
    k = 1.0 + hb_m / (2.0 * root)
    phi = wp.asin((k - 1.0) / (k + 1.0))
    return 0.25 * wp.pi + 0.5 * phi


@wp.func
def facet_score(i: int, n: wp.vec3, neighbour_offsets: wp.array[wp.int32], neighbour_indices: wp.array[wp.int32],
                damage: wp.array[wp.int32], facet_normal: wp.array[wp.vec3]):
    """Sum of (n . n_q)^2 over the neighbours q that have a facet: how well n continues them."""
    s = float(0.0)
    for k in range(neighbour_offsets[i], neighbour_offsets[i + 1]):
        q = neighbour_indices[k]
        if damage[q] != 0:
            c = wp.dot(n, facet_normal[q])
            s += c * c
    return s


@wp.func
def segment_crosses_facet(Xa: wp.vec3, Xb: wp.vec3, centre: wp.vec3, n: wp.vec3, radius: float):
    """True if the segment Xa-Xb crosses the disc of `radius` about `centre` with unit normal n."""
    sa = wp.dot(Xa - centre, n)
    sb = wp.dot(Xb - centre, n)
    if sa * sb >= 0.0:
        return False
    x = Xa + (sa / (sa - sb)) * (Xb - Xa)
    r = x - centre
    return wp.dot(r, r) <= radius * radius


@wp.func
def effective_relative_displacement(d: wp.vec3, weight: wp.vec2, n: wp.vec3):
    """The relative displacement u_j - u_i a cut pair contributes, n its facet normal oriented
    along X_j - X_i, weight = (w_n, w_t): the normal part times w_n while it opens (d . n >= 0)
    and in full while it closes, the tangential part times w_t."""
    dn = wp.dot(d, n)
    normal = dn * n
    if dn < 0.0:
        return normal + weight[1] * (d - normal)
    return weight[0] * normal + weight[1] * (d - normal)


@wp.func
def effective_force(v: wp.vec3, weight: wp.vec2, n: wp.vec3, d: wp.vec3):
    """J^T v, J = d(effective_relative_displacement)/dd at d (symmetric): the cut pair's force."""
    vn = wp.dot(v, n) * n
    if wp.dot(d, n) < 0.0:
        return vn + weight[1] * (v - vn)
    return weight[0] * vn + weight[1] * (v - vn)


@wp.func
def is_cut(weight: wp.vec2):
    """A pair whose weights differ from the intact (1, 1)."""
    return weight[0] < 1.0 or weight[1] < 1.0


@wp.func
def pair_facet_normal(Xi: wp.vec3, Xj: wp.vec3, normal: wp.vec3):
    """The facet normal oriented from i towards j."""
    if wp.dot(normal, Xj - Xi) < 0.0:
        return -normal
    return normal
