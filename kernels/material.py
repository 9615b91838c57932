"""Material laws as pure Warp functions, apart from any particle loop.

Sign convention (stated once for the whole code): stress and strain arrays are
tension-positive, as in continuum mechanics. Rock-mechanics quantities that are
compression-positive (the Hoek-Brown criterion, and every reported value whose name
says `compressive`) are negated explicitly where they are formed.
"""

from typing import Any

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.func
def green_lagrange_strain(grad_u: Any):
    """E = (F^T F - I) / 2 written with H = grad u = F - I as (H + H^T + H^T H) / 2.

    Forming it from H rather than F keeps float32 accurate at small strain.
    """
    return (grad_u + wp.transpose(grad_u) + wp.transpose(grad_u) * grad_u) * type(grad_u[0, 0])(0.5)


@wp.func
def saint_venant_kirchhoff_stress(strain: wp.mat33, lame_lambda: float, shear_modulus: float):
    """Second Piola-Kirchhoff stress S = lambda tr(E) I + 2 mu E [Pa]."""
    return lame_lambda * wp.trace(strain) * wp.identity(n=3, dtype=float) + 2.0 * shear_modulus * strain


@wp.func
def cauchy_stress(deformation_gradient: wp.mat33, pk2: wp.mat33):
    """Cauchy stress sigma = F S F^T / det F [Pa], symmetric."""
    J = wp.determinant(deformation_gradient)
    sigma = deformation_gradient * pk2 * wp.transpose(deformation_gradient) / J
    return 0.5 * (sigma + wp.transpose(sigma))


@wp.func
def principal_values_descending(sym: wp.mat33):
    """Eigenvalues of a symmetric 3x3 matrix, sorted v[0] >= v[1] >= v[2].

    Closed form (Smith 1961, trigonometric solution of the characteristic cubic), several
    times cheaper than a Jacobi eigen-decomposition. It is evaluated in float64: near two
    equal eigenvalues (uniaxial and triaxial states) the arccosine loses half the digits,
    sqrt(eps), which float64 keeps at ~1e-8 of the stress.
    """
    a = wp.mat33d(sym)
    third = wp.float64(1.0 / 3.0)
    q = wp.trace(a) * third
    p1 = a[0, 1] * a[0, 1] + a[0, 2] * a[0, 2] + a[1, 2] * a[1, 2]
    d0 = a[0, 0] - q
    d1 = a[1, 1] - q
    d2 = a[2, 2] - q
    p2 = d0 * d0 + d1 * d1 + d2 * d2 + wp.float64(2.0) * p1
    if p2 <= wp.float64(1.0e-24) * (q * q + wp.float64(1.0e-300)):
        qf = float(q)
        return wp.vec3(qf, qf, qf)  # isotropic
    p = wp.sqrt(p2 / wp.float64(6.0))
    B = (a - q * wp.identity(n=3, dtype=wp.float64)) / p
    r = wp.clamp(wp.float64(0.5) * wp.determinant(B), wp.float64(-1.0), wp.float64(1.0))
    phi = wp.acos(r) * third
    two = wp.float64(2.0)
    e0 = q + two * p * wp.cos(phi)
    e2 = q + two * p * wp.cos(phi + wp.float64(2.0 * 3.141592653589793 / 3.0))
    e1 = wp.float64(3.0) * q - e0 - e2
    return wp.vec3(float(e0), float(e1), float(e2))


@wp.func
def hoek_brown_3d_index(s1: float, s2: float, s3: float, sigma_c: float, hb_m: float, hb_s: float):
    """Failure index of the 3D Hoek-Brown criterion (Zhang and Zhu 2007), dimensionless.

    Principal stresses are COMPRESSION-POSITIVE and sorted s1 >= s2 >= s3 [Pa].

        (9 / (2 sigma_c)) tau_oct^2 + (3 / (2 sqrt 2)) m tau_oct - m sigma_m2 = s sigma_c

    with tau_oct = sqrt((s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2) / 3 and sigma_m2 = (s1 + s3) / 2.
    Returns the left side minus the right side divided by sigma_c (evaluated in units of
    sigma_c to keep float32 well scaled): >= 0 means failure.
    """
    a = (s1 - s2) / sigma_c
    b = (s2 - s3) / sigma_c
    c = (s3 - s1) / sigma_c
    tau = wp.sqrt(a * a + b * b + c * c) / 3.0
    sm2 = 0.5 * (s1 + s3) / sigma_c
    return 4.5 * tau * tau + (3.0 / (2.0 * wp.sqrt(2.0))) * hb_m * tau - hb_m * sm2 - hb_s
