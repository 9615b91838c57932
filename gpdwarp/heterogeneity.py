"""Weibull heterogeneity of particle strength (paper section 2.1; Weibull 1951).

    W(x) = (omega / lambda_0) (x / lambda_0)^(omega - 1) exp(-(x / lambda_0)^omega)

with shape omega (the homogeneity index: larger is more homogeneous) and scale lambda_0.
Mean lambda_0 Gamma(1 + 1/omega), variance lambda_0^2 [Gamma(1 + 2/omega) - Gamma(1 + 1/omega)^2].
Samples are drawn on the host with NumPy's PCG64 from the recorded seed, so the same seed
gives the same specimen on any device.
"""

from __future__ import annotations

import math

import numpy as np


def weibull_strength(count: int, omega: float | None, scale: float, seed: int) -> np.ndarray:
    """Per-particle sigma_c [Pa]; omega None or inf gives a homogeneous specimen at `scale`."""
    if omega is None or math.isinf(omega):
        return np.full(count, float(scale))
    rng = np.random.default_rng(seed)
    return scale * rng.weibull(omega, size=count)


def weibull_mean(omega: float, scale: float) -> float:
    return scale * math.gamma(1.0 + 1.0 / omega)


def weibull_variance(omega: float, scale: float) -> float:
    g1 = math.gamma(1.0 + 1.0 / omega)
    return scale**2 * (math.gamma(1.0 + 2.0 / omega) - g1 * g1)
