"""Weibull heterogeneity of particle strength (paper section 2.1; Weibull 1951).

    W(x) = (omega / lambda_0) (x / lambda_0)^(omega - 1) exp(-(x / lambda_0)^omega)

with shape omega (the homogeneity index: larger is more homogeneous) and scale lambda_0.
Mean lambda_0 Gamma(1 + 1/omega), variance lambda_0^2 [Gamma(1 + 2/omega) - Gamma(1 + 1/omega)^2].
Samples are drawn on the host with NumPy's PCG64 from the recorded seed, so the same seed
gives the same specimen on any device.

Strength scaling (weibull_scale). The paper draws every particle from the same law whatever its
volume (`strength_scaling = none`): a finer lattice then has more weak particles, and the
specimen's strength falls with dx (docs/speed-vs-error.md). Weibull's weakest-link theory
(Weibull 1939, 1951) gives a volume V the survival probability
exp(-(V / V_0) (sigma / sigma_0)^omega) for a material whose elements of volume V_0 follow the
law of scale sigma_0. With `strength_scaling = volume` a particle of volume V draws from the
scale sigma_0 (V_0 / V)^(1 / omega), so that any fixed volume of the specimen (N particles)
has the same survival law exp(-(N V / V_0) (sigma / sigma_0)^omega) at every dx.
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


STRENGTH_SCALINGS = ("none", "volume")


def weibull_scale(scale: float, omega: float | None, scaling: str, volume: float, reference_volume: float) -> float:
    """The Weibull scale [Pa] of a particle of `volume` [m^3]: `scale` itself (scaling 'none',
    the paper's per-particle draw, or a homogeneous specimen), or scale (V_0 / V)^(1 / omega)
    (scaling 'volume', V_0 = reference_volume: the volume whose elements follow `scale`)."""
    if scaling not in STRENGTH_SCALINGS:
        raise ValueError(f"strength scaling {scaling!r}: accepted are {', '.join(STRENGTH_SCALINGS)}")
    if scaling == "none" or omega is None or math.isinf(omega):
        return float(scale)
    if not (volume > 0.0 and reference_volume > 0.0):
        raise ValueError(f"volume {volume!r} and reference volume {reference_volume!r} must be > 0 [m^3]")
    return float(scale) * (reference_volume / volume) ** (1.0 / omega)


def weibull_mean(omega: float, scale: float) -> float:
    return scale * math.gamma(1.0 + 1.0 / omega)


def weibull_variance(omega: float, scale: float) -> float:
    g1 = math.gamma(1.0 + 1.0 / omega)
    return scale**2 * (math.gamma(1.0 + 2.0 / omega) - g1 * g1)
