"""Rock material: elastic constants, Hoek-Brown parameters and derived wave speeds (SI units)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from scipy.optimize import brentq


@dataclass(frozen=True)
class Material:
    """Linear-elastic, brittle rock. Defaults: Fangshan marble, paper Tables 1 and 2.

    Attributes:
        density: mass density rho [kg/m^3].
        youngs_modulus: E [Pa].
        poisson_ratio: nu [-].
        sigma_c: uniaxial compressive strength of an intact particle [Pa]; the Weibull
            scale lambda_0 when the specimen is heterogeneous.
        hb_m, hb_s: Hoek-Brown m and s [-].
    """

    density: float = 2650.0
    youngs_modulus: float = 32.0e9
    poisson_ratio: float = 0.21
    sigma_c: float = 200.0e6
    hb_m: float = 25.0
    hb_s: float = 0.86

    @property
    def lame_lambda(self) -> float:
        E, nu = self.youngs_modulus, self.poisson_ratio
        return E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def bulk_modulus(self) -> float:
        return self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def p_wave_speed(self) -> float:
        return math.sqrt((self.lame_lambda + 2.0 * self.shear_modulus) / self.density)

    @property
    def bar_wave_speed(self) -> float:
        return math.sqrt(self.youngs_modulus / self.density)

    @property
    def shear_wave_speed(self) -> float:
        return math.sqrt(self.shear_modulus / self.density)

    @property
    def rayleigh_wave_speed(self) -> float:
        """Root of the Rayleigh equation (2 - x^2)^2 = 4 sqrt(1 - k x^2) sqrt(1 - x^2), x = c_R / c_s."""
        k = (self.shear_wave_speed / self.p_wave_speed) ** 2

        def rayleigh(x: float) -> float:
            return (2.0 - x * x) ** 2 - 4.0 * math.sqrt(1.0 - k * x * x) * math.sqrt(1.0 - x * x)

        return brentq(rayleigh, 0.5, 0.9999) * self.shear_wave_speed

    @property
    def uniaxial_compressive_strength(self) -> float:
        """sqrt(s) sigma_c [Pa]: the Hoek-Brown strength of a homogeneous particle."""
        return math.sqrt(self.hb_s) * self.sigma_c

    @property
    def uniaxial_tensile_strength(self) -> float:
        """(sigma_c / 2)(sqrt(m^2 + 4 s) - m) [Pa]."""
        return 0.5 * self.sigma_c * (math.sqrt(self.hb_m**2 + 4.0 * self.hb_s) - self.hb_m)

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(
            lame_lambda=self.lame_lambda,
            shear_modulus=self.shear_modulus,
            bulk_modulus=self.bulk_modulus,
            p_wave_speed=self.p_wave_speed,
            bar_wave_speed=self.bar_wave_speed,
            shear_wave_speed=self.shear_wave_speed,
            rayleigh_wave_speed=self.rayleigh_wave_speed,
        )
        return d
