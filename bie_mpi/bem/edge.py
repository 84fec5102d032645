"""The crack front at high frequency: the half-plane (edge) response that the plane-wave impedance lacks.

A harmonic whose shear wavenumber k_s = k·k2a is too high for the mesh takes a local closure. Far from
the front each face radiates a plane S-wave, Δu = D0 = b/Z with Z = i k_s/2 (bem.operator.Operator.
impedance; units μ = a = 1, time factor e^{+ikθ}). Within a wavelength of the front the crack is locally
a half-plane, and under a traction b that is uniform on the scale 1/k_s the Wiener–Hopf solution is
exact (derived in docs/performance.md, "The edge closure"):

  antiplane (Δu·t, mode III), kernel γ_s = √(α² − k_s²) = √(α−k_s)√(α+k_s):
      Δu·t = D0·t · E(k_s d),   E(s) = (e^{iπ/4}/√π) ∫_0^s u^{-1/2} e^{−iu} du = √2 e^{iπ/4} (C(x) − i S(x)),
      x = √(2s/π) (Fresnel integrals), E(0) = 0, E(∞) = 1;  K_III = e^{iπ/4} √(k_s/2) D0·t;
  in-plane (Δu·n, mode II), kernel R(α)/(k_s² γ_s) with R the Rayleigh function: its Wiener–Hopf factor at
      0 is |K_+(0)|² = (1−ν) k_s, so K_II = e^{iπ/4} √(k_s/2) D0·n / √(1−ν). The slip takes the antiplane
      profile stretched to that tip: Δu·n = D0·n · E(k_s d/(1−ν)) (exact at the tip and far away; the
      Rayleigh wave the in-plane edge also launches is not modelled).

d is the distance to the front, n the in-plane outward normal and t = e3 × n at the nearest front point.
Checked against assembled solutions of the penny and the a/b = 2 ellipse at k2a 6–20 (docs/performance.md;
tests/unit/bem/test_edge.py runs two of them): the phase and the √k_s law hold, the magnitude within
12–30 %; what the half-plane leaves out (curvature, waves from the rest of the front) is O((k_s a)^{-1/2}).
"""
import numpy as np

from .mesh import front_foot

# Collocation points lie inside the crack (d > 0); the floor only keeps Z/E finite for a point on the front.
D_MIN = 1e-12


def profile(s):
    """E(s), the antiplane half-plane slip under uniform traction over its far-field value (s = k_s d ≥ 0)."""
    from scipy.special import fresnel      # scipy only where used (start-up, bie_mpi.bem.compiled)
    sin_part, cos_part = fresnel(np.sqrt(2.0 * np.asarray(s, dtype=float) / np.pi))
    return np.sqrt(2.0) * np.exp(0.25j * np.pi) * (cos_part - 1j * sin_part)


def sif_factors(k_s, nu):
    """(c_II, c_III): K_II = c_II D0·n, K_III = c_III D0·t at the front (D0 the far-field slip)."""
    c = np.exp(0.25j * np.pi) * np.sqrt(0.5 * k_s)
    return c / np.sqrt(1.0 - nu), c


class EdgeClosure:
    """The local closure at a set of points: per point a 2×2 impedance mapping Δu to traction."""

    def __init__(self, points, aspect, nu):
        d, _, n = front_foot(points, aspect)
        self.d = np.maximum(d, D_MIN)
        self.frame = np.stack([n, np.stack([-n[:, 1], n[:, 0]], axis=1)], axis=1)   # rows n, t (P, 2, 2)
        self.nu = float(nu)

    def profiles(self, k_s):
        """(E_n, E_t) at the points for wavenumber k_s: the in-plane and antiplane slip over D0."""
        return profile(k_s * self.d / (1.0 - self.nu)), profile(k_s * self.d)

    def impedance(self, k_s):
        """(P, 2, 2) complex: traction = Z_p Δu_p, Z_p = Fᵀ diag(Z/E_n, Z/E_t) F, Z = i k_s/2, F = (n; t)."""
        e_n, e_t = self.profiles(k_s)
        z = 0.5j * k_s
        diag = np.stack([z / e_n, z / e_t], axis=1)
        return np.einsum("pai,pa,paj->pij", self.frame, diag, self.frame)

    def far_slip(self, du, k_s):
        """D0 (P, 2) in (x1, x2) from Δu (P, 2) of the closure: each frame component over its profile."""
        e_n, e_t = self.profiles(k_s)
        local = np.einsum("paj,pj->pa", self.frame, du) / np.stack([e_n, e_t], axis=1)
        return np.einsum("pai,pa->pi", self.frame, local)
