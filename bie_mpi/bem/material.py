"""Elastic constants from (E, ν, ρ): μ, λ, wave speeds c1 (P) and c2 (S)."""
from dataclasses import dataclass
import math


@dataclass(frozen=True)
class Material:
    E: float
    nu: float
    rho: float

    @classmethod
    def from_case(cls, m):
        return cls(m["E"], m["nu"], m["rho"])

    @property
    def mu(self):
        """μ = E / (2(1 + ν))."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lam(self):
        """λ = E ν / ((1 + ν)(1 − 2ν))."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @property
    def c2(self):
        """Shear wave speed √(μ/ρ)."""
        return math.sqrt(self.mu / self.rho)

    @property
    def c1(self):
        """Longitudinal wave speed √((λ + 2μ)/ρ)."""
        return math.sqrt((self.lam + 2.0 * self.mu) / self.rho)
