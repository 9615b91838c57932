"""Smoothing kernel: Wendland C2 in 3D, as pure Warp functions.

W(r, h) = alpha (1 - q/2)^4 (2 q + 1),  q = r / h in [0, 2],  alpha = 21 / (16 pi h^3)
(Wendland 1995; Dehnen and Aly 2012, MNRAS 425:1068, table 1 with support 2h).

gpdwarp uses h = 1.2 dx, support radius 2h = 2.4 dx: an interior particle of a cubic
lattice has 56 neighbours (shells at dx, sqrt2 dx, sqrt3 dx, 2 dx, sqrt5 dx; the next
shell at sqrt6 dx = 2.449 dx is outside). Wendland C2 is chosen over the cubic spline
because it has no pairing instability and a positive Fourier transform.
"""

import warp as wp

wp.set_module_options({"enable_backward": False})

SMOOTHING_LENGTH_RATIO = 1.2  # h / dx
SUPPORT_FACTOR = 2.0  # support radius / h


@wp.func
def wendland_c2(r: float, h: float):
    """Kernel value W [1/m^3] at distance r [m] for smoothing length h [m]."""
    q = r / h
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    a2 = a * a
    return 21.0 / (16.0 * wp.pi * h * h * h) * a2 * a2 * (2.0 * q + 1.0)


@wp.func
def wendland_c2_derivative(r: float, h: float):
    """dW/dr [1/m^4] at distance r [m]; always <= 0."""
    q = r / h
    if q >= 2.0:
        return 0.0
    a = 1.0 - 0.5 * q
    # d/dq[(1 - q/2)^4 (2q + 1)] = -5 q (1 - q/2)^3
    return 21.0 / (16.0 * wp.pi * h * h * h * h) * (-5.0 * q) * a * a * a


@wp.func
def wendland_c2_value_and_slope(q: float, inv_h: float):
    """(W [1/m^3], -dW/dr [1/m^4] >= 0) at q = r / h, from 1/h: no division (the force kernel's
    inner loop, where every division costs; kernels/forces.py). Zero from q = 2 on."""
    a = wp.max(1.0 - 0.5 * q, 0.0)
    a3 = a * a * a
    c = 21.0 / (16.0 * wp.pi) * inv_h * inv_h * inv_h
    return wp.vec2(c * a3 * a * (2.0 * q + 1.0), c * inv_h * 5.0 * q * a3)


@wp.func
def kernel_gradient(x_ij: wp.vec3, h: float):
    """grad_i W(|x_i - x_j|) [1/m^4] for x_ij = x_i - x_j; zero at r = 0."""
    r = wp.length(x_ij)
    if r < 1.0e-12 * h:
        return wp.vec3(0.0)
    return wendland_c2_derivative(r, h) / r * x_ij


@wp.kernel
def evaluate_wendland_forms(
    r: wp.array[float],
    h: float,
    # outputs
    out: wp.array[wp.vec4],
):
    """(W, -dW/dr) from wendland_c2_value_and_slope and from wendland_c2 / wendland_c2_derivative (tests)."""
    i = wp.tid()
    w = wendland_c2_value_and_slope(r[i] / h, 1.0 / h)
    out[i] = wp.vec4(w[0], w[1], wendland_c2(r[i], h), -wendland_c2_derivative(r[i], h))
