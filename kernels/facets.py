"""Crack planes through particles: geometry shared by the laws that give a failed particle a plane.

The fault law (kernels/fault.py) orients a crack plane with these functions: a normal's sign
convention, the principal axes of a stress, and how well a plane continues its cracked neighbours'
planes. (The pair law's facet geometry, the pairs resolved on a facet and their effective relative
displacement, left with that law on 2026-12-23: commit 7b80063.)
"""

import warp as wp

wp.set_module_options({"enable_backward": False})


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
