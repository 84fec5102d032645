"""Stress intensity factors along the front from Δu near it; static references.

Seed eqs. (26)–(27), in units μ = 1, a = 1 (K in units τ√a):
    K_II = 1/(4(1−ν)) √(2π/d) Δu·n,   K_III = 1/4 √(2π/d) Δu·t,   t = e3 × n,  d → 0.
Estimators, from the element rows k = 0..m−1 of each front station (centroid distance d_k):
  front  eq. (26) on the front element alone: biased by a fixed +25 % that never shrinks;
  sqrt   least squares Δu = c √d over the rows: biased by the same row pattern, slow convergence;
  tip    (default) each row's eq. (26) value divided by ρ_k, then a line in d extrapolated to d = 0.
         ρ_k is the universal ratio of the collocation solution to the exact √d profile in row k
         near a straight front (ρ_0 = 1.2533 ≈ √(π/2), ρ_1 = 1.0854, ρ_2 = 1.0509, ...). It is a
         property of piecewise-constant collocation of the hypersingular operator: element strips
         parallel to a straight front reduce the 3-D equations exactly to the 2-D ones (mode II and
         III alike, any ν), so ρ_k is computed from the 2-D Toeplitz system (tip_factors).
The static references are Kassir & Sih's (penny limit for a = b), `../shared/reference/README.md`:
    K_II = τ k² √(πb) k′ cos β / [B (sin²β + k′² cos²β)^¼],
    K_III = −(1−ν) τ k² √(πb) sin β / [B (sin²β + k′² cos²β)^¼],
    B = (k² − ν) E(k) + ν k′² K(k),  k² = 1 − b²/a², k′ = b/a   (seed eq. (33) prints ν k′ K: a misprint).
"""
import numpy as np
from functools import lru_cache


from ..bem.edge import EdgeClosure, sif_factors
from ..bem.mesh import front_foot
from ..bem.rays import weight


# Below this k² = 1 − b²/a², k²/B is taken from its series: B itself cancels to O(k²), losing digits.
PENNY_SERIES = 1e-5
# Steps of the arithmetic–geometric mean in complete_elliptic (its error squares every step).
AGM_STEPS = 10


def complete_elliptic(m):
    """(K(m), E(m)), the complete elliptic integrals of parameter m = k² ∈ [0, 1), by the arithmetic–
    geometric mean: a, b, c = 1, √(1 − m), √m; a, b, c ← (a + b)/2, √(ab), (a − b)/2 until c = 0;
    K = π/(2a), E = K (1 − Σ_n 2^(n−1) c_n²) (Abramowitz & Stegun 17.6). Quadratic convergence: 6
    steps reach rounding for m ≤ 0.99; AGM_STEPS = 10 covers m up to 1 − 1e-12."""
    a, b, c = 1.0, np.sqrt(1.0 - m), np.sqrt(m)
    total, power = 0.5 * c * c, 0.5
    for _ in range(AGM_STEPS):
        a, b, c = 0.5 * (a + b), np.sqrt(a * b), 0.5 * (a - b)
        power *= 2.0
        total += power * c * c
    k = np.pi / (2.0 * a)
    return k, k * (1.0 - total)


def _k2_over_B(aspect, nu):
    """k²/B of Kassir & Sih (series near the penny, where B cancels to O(k²))."""
    k2 = 1.0 - aspect ** 2
    if k2 < PENNY_SERIES:
        # k²/B from E, K to O(k⁴): B = (π/2)[k²(1 − ν/2) − k⁴(1/4 + ν/16)] (→ 4/(π(2−ν)) at b = a)
        return (2.0 / np.pi) / ((1.0 - nu / 2.0) - k2 * (0.25 + nu / 16.0))
    K, E = complete_elliptic(k2)
    return k2 / ((k2 - nu) * E + nu * aspect ** 2 * K)


def static_sif(beta, aspect, nu, tau=1.0):
    """Exact static (K_II, K_III)(β) for shear τ along x1, units τ√a (a = 1, b = aspect)."""
    beta = np.asarray(beta, dtype=float)
    factor = _k2_over_B(aspect, nu)
    g = (np.sin(beta) ** 2 + aspect ** 2 * np.cos(beta) ** 2) ** 0.25
    root = np.sqrt(np.pi * aspect)
    return (tau * factor * root * aspect * np.cos(beta) / g,
            -(1.0 - nu) * tau * factor * root * np.sin(beta) / g)


def static_centre_slip(aspect, nu):
    """Exact static Δu1 at the centre, units τa/μ: 2(1−ν) b k²/B (penny: 8(1−ν)/(π(2−ν)))."""
    return 2.0 * (1.0 - nu) * aspect * _k2_over_B(aspect, nu)


def _fit_sqrt(d, u):
    """c in u ≈ c √d (least squares): (S,) from d, u of shape (S, m)."""
    s = np.sqrt(d)
    return np.sum(s * u, axis=-1) / np.sum(s * s, axis=-1)


@lru_cache(maxsize=None)
def tip_factors(m, n=8000):
    """ρ_k, k < m: collocation Δu over exact √ profile in row k from the front, as n → ∞.

    2-D crack (−1, 1), n equal elements, collocation at centres: H_ij = 1/(x_i − b_j) − 1/(x_i − a_j)
    (finite part of ∫ dξ/(x − ξ)² over element j), H u = −1 has the exact solution √(1 − x²)/π.
    The error of ρ_k is O(1/n); Richardson extrapolation over n and 2n.
    """
    from scipy.linalg import solve_toeplitz      # here: only piecewise constants' tip estimator needs it

    def ratios(n):
        h = 2.0 / n
        dist = np.arange(n) * h
        u = solve_toeplitz(1.0 / (dist - h / 2) - 1.0 / (dist + h / 2), -np.ones(n))
        x = 1.0 - h * (np.arange(m) + 0.5)
        return u[::-1][:m] * np.pi / np.sqrt(1.0 - x ** 2)
    return tuple(2.0 * ratios(2 * n) - ratios(n))


def _fit_tip(d, u):
    """c of u/ρ_k ≈ √d (c + c' d): a line in d through the bias-free row values, at d = 0."""
    m = d.shape[1]
    rows = u / np.sqrt(d) / np.array(tip_factors(m))
    if m == 1:
        return rows[..., 0]
    dm = d - d.mean(axis=1, keepdims=True)
    slope = np.sum(dm * rows, axis=-1) / np.sum(dm * dm, axis=-1)
    return rows.mean(axis=-1) - slope * d.mean(axis=1)


class FrontStations:
    """The front stations of a mesh: for each, the elements of its first m rows and their geometry."""

    def __init__(self, mesh, rows):
        if rows > mesh.band_rings:
            raise ValueError(f"solver.sif_rows = {rows}: must not exceed mesh.band_rings = {mesh.band_rings}")
        n_q = int(np.sum((mesh.ring == 0) & (mesh.station >= 0))) // (1 if mesh.quarter else 4)
        image = np.arange(mesh.n) // (mesh.n // (1 if mesh.quarter else 4))
        key = image * n_q + mesh.station
        self.index = np.full((key.max() + 1, rows), -1)
        for k in range(rows):
            sel = np.nonzero((mesh.ring == k) & (mesh.station >= 0))[0]
            self.index[key[sel], k] = sel
        d, beta, n = front_foot(mesh.centroids[self.index.reshape(-1)], mesh.aspect)
        shape = self.index.shape
        self.d = d.reshape(shape)
        self.n = n.reshape(shape + (2,))
        self.beta = np.mod(beta.reshape(shape)[:, 0], 2 * np.pi)
        self.quarter = mesh.quarter

    def sif(self, du, nu, method="tip"):
        """Complex (K_II, K_III) at the stations from complex Δu (..., N, 2) (units τ√a); linear in Δu."""
        u = np.take(du, self.index, axis=-2)   # (..., S, m, 2)
        un = np.sum(u * self.n, axis=-1)
        ut = u[..., 1] * self.n[..., 0] - u[..., 0] * self.n[..., 1]  # Δu·t, t = (−n2, n1)
        if method == "front":
            cn, ct = un[..., 0] / np.sqrt(self.d[:, 0]), ut[..., 0] / np.sqrt(self.d[:, 0])
        elif method == "sqrt":
            cn, ct = _fit_sqrt(self.d, un), _fit_sqrt(self.d, ut)
        elif method == "tip":
            cn, ct = _fit_tip(self.d, un), _fit_tip(self.d, ut)
        else:
            raise ValueError(f"solver.sif_method = {method!r}: must be tip, sqrt or front")
        root = np.sqrt(2 * np.pi)
        return root * cn / (4 * (1 - nu)), root * ct / 4


class FrontValues:
    """The SIFs of the √-weighted families from φ at the front, Δu = w·φ, w = √(1 − ρ²), ρ² = x1² + x2²/b²:
    near the front 1 − ρ² = G d + O(d²), G = |∇ρ²| = 2√(X1² + X2²/b⁴), so eq. (26)–(27) become

        K_II = √(2πG) φ·n / (4(1−ν)),   K_III = √(2πG) φ·t / 4,

    with φ(X) = Σ_j L_j(X) Δu_j / w(y_j) from the front element's own nodal basis (bem.basis), at X the
    front point nearest its centroid: one station per front element, no fit over rows."""

    def __init__(self, mesh, basis, nu):
        self.elem = np.nonzero((mesh.ring == 0) & (mesh.station >= 0))[0]
        _, beta, self.n = front_foot(mesh.centroids[self.elem], mesh.aspect)
        X = np.stack([np.cos(beta), mesh.aspect * np.sin(beta)], axis=-1)
        self.G = 2.0 * np.sqrt(X[:, 0] ** 2 + X[:, 1] ** 2 / mesh.aspect ** 4)
        w = weight(basis.points[self.elem], mesh.aspect)
        self.L0 = basis.values(X[:, None, :], self.elem)[:, 0]           # (S, M): the nodal basis at X
        self.L = self.L0 / w                                            # φ(X) = Σ_j L_j Δu_j / w_j
        self.m = basis.m
        self.beta = np.mod(beta, 2 * np.pi)
        self.edge = EdgeClosure(basis.points[self.elem].reshape(-1, 2), mesh.aspect, nu)

    def sif(self, du, nu, method=None):
        """Complex (K_II, K_III) at the stations from complex Δu (..., N·M, 2) at the collocation points."""
        u = du.reshape(du.shape[:-2] + (-1, self.m, 2))[..., self.elem, :, :]     # (..., S, M, 2)
        phi = np.einsum("sm,...smc->...sc", self.L, u)
        un = np.sum(phi * self.n, axis=-1)
        ut = phi[..., 1] * self.n[:, 0] - phi[..., 0] * self.n[:, 1]
        root = np.sqrt(2 * np.pi * self.G)
        return root * un / (4 * (1 - nu)), root * ut / 4

    def edge_sif(self, du, k_s):
        """Complex (K_II, K_III) at the stations of a harmonic on the edge closure (bem.edge): the far-field
        slip D0 of the front elements' points, D0(X) = Σ_j L_j(X) D0_j, times the half-plane factors."""
        u = du.reshape(-1, self.m, 2)[self.elem].reshape(-1, 2)
        d0 = self.edge.far_slip(u, k_s).reshape(-1, self.m, 2)
        d0x = np.einsum("sm,smc->sc", self.L0, d0)
        c_ii, c_iii = sif_factors(k_s, self.edge.nu)
        return c_ii * np.sum(d0x * self.n, axis=-1), c_iii * (d0x[:, 1] * self.n[:, 0] - d0x[:, 0] * self.n[:, 1])


def even_extrapolate(x, y, x0):
    """Value at x0 of y(x) even about x0, from the two samples nearest x0: y ≈ c0 + c2 (x − x0)²."""
    order = np.argsort(np.abs(x - x0))[:2]
    s = (x[order] - x0) ** 2
    v = y[order]
    return (v[0] * s[1] - v[1] * s[0]) / (s[1] - s[0])


def at_front(beta, r_ii, r_iii):
    """(r_ii at β = 0, r_iii at β = 90°) from values at the sorted stations β of the first quadrant:
    even extrapolation (the SIF ratios are even about both axes of the ellipse)."""
    first = beta < np.pi / 2
    return (float(even_extrapolate(beta[first], r_ii[first], 0.0)),
            float(even_extrapolate(beta[first], r_iii[first], np.pi / 2)))
