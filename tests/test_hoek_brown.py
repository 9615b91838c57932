"""The 3D Hoek-Brown criterion (Zhang and Zhu 2007) against its analytic strengths (PHYSICS.md s.3).

Each strength is found by bisection on the Warp function itself (float32), then compared
with the closed form in float64. float32 evaluates the dimensionless index to ~1e-7 of its
terms; near a root whose slope is O(1) in units of sigma_c, the root is good to ~1e-6: the
issue's 1e-5 relative bound holds with a margin.
"""

import math

import numpy as np
import pytest
import warp as wp

from gpdwarp.kernels.material import evaluate_failure_mode, evaluate_hoek_brown_index

SIGMA_C, M, S = 200.0e6, 25.0, 0.86


def index(principal, device, sigma_c=SIGMA_C, m=M, s=S):
    p = wp.array(np.asarray(principal, np.float32).reshape(-1, 3), dtype=wp.vec3, device=device)
    out = wp.zeros(p.shape[0], dtype=float, device=device)
    wp.launch(evaluate_hoek_brown_index, dim=p.shape[0], inputs=[p, sigma_c, m, s], outputs=[out], device=device)
    return out.numpy()


def strength(path, device, lo, hi, **kw):
    """Load factor x in [lo, hi] at which index(path(x)) crosses zero (inside at lo, failed at hi)."""
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if index(path(mid), device, **kw)[0] >= 0.0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def hb2d_triaxial(s3, sigma_c=SIGMA_C, m=M, s=S):
    """Original Hoek-Brown: (s1 - s3)^2 = m sigma_c s3 + s sigma_c^2."""
    return s3 + math.sqrt(m * sigma_c * s3 + s * sigma_c**2)


def test_uniaxial_compression_strength(device):
    x = strength(lambda x: (x, 0.0, 0.0), device, 0.0, 400e6)
    assert x == pytest.approx(math.sqrt(S) * SIGMA_C, rel=1e-5)
    assert x == pytest.approx(185.47e6, rel=1e-4)  # PHYSICS.md's figure, given to 5 digits


def test_uniaxial_tensile_strength(device):
    x = strength(lambda x: (0.0, 0.0, -x), device, 0.0, 50e6)
    assert x == pytest.approx(0.5 * SIGMA_C * (math.sqrt(M * M + 4 * S) - M), rel=1e-5)
    assert x == pytest.approx(6.871e6, rel=1e-3)


def test_hydrostatic_tensile_strength(device):
    x = strength(lambda x: (-x, -x, -x), device, 0.0, 50e6)
    assert x == pytest.approx(S * SIGMA_C / M, rel=1e-5)
    assert x == pytest.approx(6.88e6, rel=1e-3)


@pytest.mark.parametrize("s3", [5e6, 20e6, 60e6])
def test_triaxial_compression_and_extension_reduce_to_hoek_brown(device, s3):
    exact = hb2d_triaxial(s3)
    compression = strength(lambda x: (x, s3, s3), device, s3, 1e9)  # s2 = s3
    assert compression == pytest.approx(exact, rel=1e-5)
    extension = strength(lambda x: (x, x, s3), device, s3, 1e9)  # s1 = s2
    assert extension == pytest.approx(exact, rel=1e-5)


@pytest.mark.parametrize("b, table", [(0.0, 100.0), (0.25, 145.4), (0.5, 168.5), (0.75, 145.4), (1.0, 100.0)])
def test_intermediate_principal_stress_table(device, b, table):
    """s = 1, m = 10, sigma_c = 100 MPa, s3 = 0, s2 = b s1 (Zhang and Zhu 2007)."""
    kw = dict(sigma_c=100e6, m=10.0, s=1.0)
    x = strength(lambda x: (x, b * x, 0.0), device, 0.0, 1e9, **kw)
    # closed form: (9 / (2 sc)) k^2 x^2 + (3 m k / (2 sqrt 2) - m / 2) x - s sc = 0, tau_oct = k x
    k = math.sqrt((1 - b) ** 2 + b * b + 1.0) / 3.0
    a2, a1, a0 = 4.5 * k * k / 100e6, 3.0 * 10.0 * k / (2.0 * math.sqrt(2.0)) - 5.0, -100e6
    exact = (-a1 + math.sqrt(a1 * a1 - 4 * a2 * a0)) / (2 * a2)
    assert x == pytest.approx(exact, rel=1e-5)
    assert x / 1e6 == pytest.approx(table, abs=0.06)  # the table is rounded to 0.1 MPa


def test_failure_mode_sign_convention(device):
    """Tension-positive Cauchy tensors in, mode codes out: 0 inside, 1 tensile, 2 shear."""
    mpa = 1e6
    cases = [
        (np.diag([0.0, -150.0, 0.0]) * mpa, 0),  # uniaxial compression below 185 MPa
        (np.diag([0.0, -190.0, 0.0]) * mpa, 2),  # above it; s3 = 0 is not tensile, so shear
        (np.diag([-5.0, -260.0, -5.0]) * mpa, 2),  # confined: all compressive, beyond 248.7 MPa -> shear
        (np.diag([7.0, 0.0, 0.0]) * mpa, 1),  # uniaxial tension beyond 6.871 MPa -> tensile
        (np.diag([6.5, 0.0, 0.0]) * mpa, 0),
        # 120 MPa axial with lateral tension t: (120 + t)^2 = -5000 t + 34400 fails at t = 3.81 MPa
        (np.diag([4.0, -120.0, 4.0]) * mpa, 1),
        (np.diag([3.0, -120.0, 3.0]) * mpa, 0),
    ]
    stress = wp.array(np.array([c[0] for c in cases], np.float32), dtype=wp.mat33, device=device)
    sigma_c = wp.full(len(cases), SIGMA_C, dtype=float, device=device)
    mode = wp.zeros(len(cases), dtype=wp.int32, device=device)
    wp.launch(evaluate_failure_mode, dim=len(cases), inputs=[stress, sigma_c, M, S], outputs=[mode], device=device)
    assert mode.numpy().tolist() == [c[1] for c in cases]
