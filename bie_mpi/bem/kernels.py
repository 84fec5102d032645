"""Traction kernel of a planar crack (x3 = 0) under tangential displacement discontinuities.

Time convention e^{iwt}, outgoing waves e^{-ikr}.  For r = y - x in the plane, r = |r|, r^ = r/r:

    F_ab(r) = mu/(4 pi r^3) [A(r) delta_ab + B(r) r^_a r^_b],        a, b = 1, 2,

from g_k = e^{-ikR}/(4 pi R), mu G_ij = g2 delta_ij + k2^-2 d_i d_j (g2 - g1) and
F_ab = -mu [delta_ab d33 g2 + d_ab g2 + (4/k2^2) d_ab33 (g2 - g1)] at x3 = 0.
With z2 = -i k2 r, z1 = gamma z2, gamma = c2/c1 = k1/k2:

    A = 2 e^{z2}(1 - z2) + (4/z2^2)[e^{z2} P(z2) - e^{z1} P(z1)],            P(z) = z^2 - 3z + 3
    B = -e^{z2} P(z2) + (4/z2^2)[e^{z2} Q(z2) - e^{z1} Q(z1)],   Q(z) = z^3 - 6z^2 + 15z - 15
      = sum_n z2^n/n! a2_n + z1^n/n! a1_n  (coefficients in series_coefficients).

Static values A0 = 2 gamma^2 = (1-2nu)/(1-nu), B0 = 3(1 - 2 gamma^2) = 3nu/(1-nu).
The n = 1 terms vanish, so dA = A - A0 and dB = B - B0 are O((k2 r)^2); the odd n = 3 term
(Im, O(r^0) in F) is in A only, i.e. isotropic, as it must be since Im G is smooth.
"""
import numpy as np

# Defaults of the hybrid: series below SWITCH with N_TERMS terms, closed form above, where both are
# accurate (see dynamic_coefficients; measured: docs/performance.md, "Kernel accuracy").
SWITCH = 2.5
N_TERMS = 30


def wave_ratio(nu):
    """gamma = c2/c1 = sqrt((1 - 2nu) / (2(1 - nu)))."""
    return np.sqrt((1.0 - 2.0 * nu) / (2.0 * (1.0 - nu)))


def static_coefficients(nu):
    """(A0, B0) = ((1 - 2nu)/(1 - nu), 3nu/(1 - nu)) = (2 gamma^2, 3(1 - 2 gamma^2))."""
    return (1.0 - 2.0 * nu) / (1.0 - nu), 3.0 * nu / (1.0 - nu)


def series_coefficients(n, gamma):
    """Series coefficients (a2, a1 for A; b2, b1 for B) of z2^n/n! and z1^n/n!:
    a2 = -2n(n-1)/(n+2), a1 = -4g^2(n-1)/(n+2), b2 = -(n-1)(n-2)(n-3)/(n+2), b1 = -4g^2(n-1)(n-3)/(n+2)."""
    g2 = gamma * gamma
    return (-2.0 * n * (n - 1) / (n + 2), -4.0 * g2 * (n - 1) / (n + 2),
            -(n - 1) * (n - 2) * (n - 3) / (n + 2), -4.0 * g2 * (n - 1) * (n - 3) / (n + 2))


def _series(k2r, gamma, n_terms):
    """dA, dB = sum_{n=2}^{n_terms+1} (z2^n a2_n + z1^n a1_n)/n!, (same with b).

    z2 = -i k2r is imaginary, so with c_n = (-i)^n (a2_n + gamma^n a1_n)/n! the sum is a polynomial
    in the real x = k2r: even n give the real part, odd n the imaginary part, each by Horner in x^2.
    """
    x = np.asarray(k2r, dtype=float)
    ca, cb = _series_polynomials(gamma, n_terms)
    x2 = x * x
    out = []
    for c in (ca, cb):
        even, odd = c[0::2].real, c[1::2].imag
        re = np.full(x.shape, even[-1])
        for a in even[-2::-1]:
            re = re * x2 + a
        im = np.full(x.shape, odd[-1])
        for a in odd[-2::-1]:
            im = im * x2 + a
        out.append(x2 * (re + 1j * x * im))
    return out[0], out[1]


def _series_polynomials(gamma, n_terms):
    """Coefficients of x^(n-2), n = 2 .. n_terms+1, of dA and dB as polynomials in x = k2r."""
    n = np.arange(2, n_terms + 2, dtype=float)
    a2, a1, b2, b1 = series_coefficients(n, gamma)
    fact = np.cumprod(np.concatenate([[2.0], n[1:]]))  # n!
    phase = (-1j) ** np.arange(2, n_terms + 2) * (1.0 + 0j)
    g = gamma ** n
    return phase * (a2 + g * a1) / fact, phase * (b2 + g * b1) / fact


def _closed(k2r, gamma):
    """dA, dB from the closed form minus (A0, B0); 0 at k2r = 0."""
    zero = k2r == 0
    z2 = -1j * np.where(zero, 1.0, k2r)
    z1 = gamma * z2
    e2, e1 = np.exp(z2), np.exp(z1)
    c = 4.0 / (z2 * z2)
    A = 2.0 * e2 * (1.0 - z2) + c * (e2 * (z2 * z2 - 3.0 * z2 + 3.0) - e1 * (z1 * z1 - 3.0 * z1 + 3.0))
    B = (-e2 * (z2 * z2 - 3.0 * z2 + 3.0)
         + c * (e2 * (((z2 - 6.0) * z2 + 15.0) * z2 - 15.0) - e1 * (((z1 - 6.0) * z1 + 15.0) * z1 - 15.0)))
    g2 = gamma * gamma
    return np.where(zero, 0.0, A - 2.0 * g2), np.where(zero, 0.0, B - 3.0 * (1.0 - 2.0 * g2))


def dynamic_coefficients(k2r, gamma, method="hybrid", switch=SWITCH, n_terms=N_TERMS):
    """(dA, dB) = (A - A0, B - B0), complex, shaped like k2r (real, >= 0).

    method: "series" (n = 2 .. n_terms+1), "closed" (closed form minus A0, B0), or "hybrid"
    (series for k2r < switch, closed form elsewhere).  Why each fails where it does:
    series  -- terms grow to ~e^{k2r}/sqrt(2 pi k2r) before cancelling, so the rounding error grows
               with k2r whatever n_terms, and the truncation needs more terms as k2r grows;
    closed  -- (4/z2^2)[...] cancels O(1/z2^2) terms down to dA, dB = O(z2^2): rel. error
               ~ eps/(k2r)^4 for dA, ~ eps/(gamma^4 (k2r)^4) for dB (dB ~ -gamma^4 (k2r)^2/2),
               so it is lost towards k2r -> 0.
    Defaults SWITCH = 2.5, N_TERMS = 30: both methods <= 1e-14 there (the measured thresholds of
    each: docs/performance.md, "Kernel accuracy").
    """
    k2r = np.asarray(k2r, dtype=float)
    if method == "series":
        return _series(k2r, gamma, n_terms)
    if method == "closed":
        return _closed(k2r, gamma)
    if method != "hybrid":
        raise ValueError(f"method must be 'hybrid', 'series' or 'closed', not {method!r}")
    dA = np.empty(k2r.shape, dtype=complex)
    dB = np.empty(k2r.shape, dtype=complex)
    low = k2r < switch
    dA[low], dB[low] = _series(k2r[low], gamma, n_terms)
    dA[~low], dB[~low] = _closed(k2r[~low], gamma)
    return dA, dB


def _kernel(r1, r2, scale, A, B):
    """(F11, F12, F22) = scale/r^3 [A delta + B r^ r^]."""
    r = np.hypot(r1, r2)
    s = scale / r ** 3
    c, d = r1 / r, r2 / r
    return s * (A + B * c * c), s * (B * c * d), s * (A + B * d * d)


def static_kernel(r1, r2, mu, nu):
    """F_static = mu/(4 pi (1-nu) r^3) [(1-2nu) delta + 3nu r^ r^]; returns (F11, F12, F22)."""
    A0, B0 = static_coefficients(nu)
    return _kernel(np.asarray(r1, float), np.asarray(r2, float), mu / (4.0 * np.pi), A0, B0)


def dynamic_remainder(r1, r2, k2, gamma, mu, **coeff_opts):
    """F - F_static = mu/(4 pi r^3) [dA delta + dB r^ r^] (complex), dA, dB at k2 r; returns (dF11, dF12, dF22).
    coeff_opts go to dynamic_coefficients."""
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    dA, dB = dynamic_coefficients(k2 * np.hypot(r1, r2), gamma, **coeff_opts)
    return _kernel(r1, r2, mu / (4.0 * np.pi), dA, dB)


# Spacing of the table of (dA, dB) in k2·r: cubic interpolation errs by ≤ STEP⁴/24 · max|d⁴/dx⁴| ≈ 4e-14
# (|d⁴/dx⁴| ≲ 1 for these entire functions of k2·r on the crack), against |A0|, |B0| ~ 1 of the static part.
TABLE_STEP = 1e-3


class CoefficientTable:
    """(dA, dB)(k2·r) by 4-point Lagrange interpolation in a table on [−STEP, k2·r_max + 2 STEP] (for the
    quadrature of the √-weighted families: bem.compiled); table values from dynamic_coefficients."""

    def __init__(self, k2, gamma, r_max, **coeff_opts):
        self.k2 = float(k2)
        n = int(np.ceil(self.k2 * r_max / TABLE_STEP)) + 4
        x = (np.arange(n) - 1) * TABLE_STEP
        dA, dB = dynamic_coefficients(np.abs(x), gamma, **coeff_opts)
        # at x = −STEP: dA, dB are even in their real and odd in their imaginary parts (the series in x)
        dA[0], dB[0] = dA[0].conjugate(), dB[0].conjugate()
        self.table = np.stack([dA, dB], axis=-1)

    def __call__(self, r):
        from . import compiled          # numba: loaded only by the runs that use the √-weighted families
        r = np.asarray(r, dtype=float)
        dA, dB = compiled.table_coefficients(r.reshape(-1), self.k2, TABLE_STEP, self.table)
        return dA.reshape(r.shape), dB.reshape(r.shape)
