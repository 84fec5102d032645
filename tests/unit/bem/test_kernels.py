"""Tests of bie_mpi.kernels: coefficients against mpmath, the derivation, the static limit, the seed misprint."""
import mpmath as mp
import numpy as np
import pytest

from bie_mpi.bem.kernel_reference import REL_TOL, reference_coefficients
from bie_mpi.bem.kernels import (SWITCH, dynamic_coefficients, dynamic_remainder, static_coefficients,
                                static_kernel, wave_ratio)

NUS = (0.0, 0.25, 0.45)
# Series vs closed form measured <= 4e-14 on [SWITCH/2, 1.5 SWITCH] (closed-form dB worst, ~eps/(k2r)^4).
SWITCH_TOL = 1e-12
# Brief's bound; measured agreement ~8e-16 (mpmath.diff at dps 30 is far more accurate than float64).
DERIV_TOL = 1e-9


def seed_printed_dB(k2r, gamma, n_terms=40):
    """dB as printed in the seed paper (eqs. 21-23), the misprint kept:
    sum_{n>=2} -(n-1)(n-2)(n-3)/(n+2) z2^n/n!  +  sum_{n>=3} -4 gamma^2 (n-1)(n-2)/(n+2) z1^n/n!
    (ours: -4 gamma^2 (n-1)(n-3)/(n+2) from n = 2).  The overall sign of the l1 sum is taken as ours;
    the argument below does not depend on it."""
    z2 = -1j * np.asarray(k2r, float)
    z1 = gamma * z2
    out = np.zeros_like(z2)
    for n in range(2, n_terms + 2):
        f = 1.0 / float(mp.factorial(n))
        out += -(n - 1) * (n - 2) * (n - 3) / (n + 2) * z2 ** n * f
        if n >= 3:
            out += -4 * gamma ** 2 * (n - 1) * (n - 2) / (n + 2) * z1 ** n * f
    return out


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


@pytest.mark.parametrize("nu", NUS)
def test_hybrid_against_mpmath(nu):
    x = np.logspace(-6, np.log10(40.0), 241)
    ref = np.array([reference_coefficients(xi, nu) for xi in x])
    dA, dB = dynamic_coefficients(x, wave_ratio(nu))
    assert _rel(dA, ref[:, 0]).max() <= REL_TOL
    assert _rel(dB, ref[:, 1]).max() <= REL_TOL


@pytest.mark.parametrize("nu", NUS)
def test_series_and_closed_agree_near_switch(nu):
    x = np.linspace(0.5 * SWITCH, 1.5 * SWITCH, 51)
    s = dynamic_coefficients(x, wave_ratio(nu), method="series")
    c = dynamic_coefficients(x, wave_ratio(nu), method="closed")
    for a, b in zip(s, c):
        assert _rel(a, b).max() <= SWITCH_TOL


@pytest.mark.parametrize("nu", NUS)
def test_static_limit(nu):
    g = wave_ratio(nu)
    A0, B0 = static_coefficients(nu)
    assert A0 == pytest.approx((1 - 2 * nu) / (1 - nu), rel=1e-15)
    assert B0 == pytest.approx(3 * nu / (1 - nu), rel=1e-15, abs=1e-15)
    assert (A0, B0) == pytest.approx((2 * g * g, 3 * (1 - 2 * g * g)), rel=1e-14, abs=1e-15)
    # leading terms (n = 2): dA = (1 + gamma^4)(k2r)^2/2, dB = -gamma^4 (k2r)^2/2; next term O(k2r) relative
    x = np.array([1e-5, 1e-4, 1e-3])
    for method in ("series", "hybrid"):
        dA, dB = dynamic_coefficients(x, g, method=method)
        np.testing.assert_allclose(dA / x ** 2, (1 + g ** 4) / 2, rtol=10 * x.max())
        np.testing.assert_allclose(dB / x ** 2, -g ** 4 / 2, rtol=10 * x.max())
    # the static kernel is the textbook one
    r1, r2, mu = 0.3, -0.7, 2.5
    r = np.hypot(r1, r2)
    F = static_kernel(r1, r2, mu, nu)
    c = mu / (4 * np.pi * (1 - nu) * r ** 3)
    want = (c * ((1 - 2 * nu) + 3 * nu * r1 * r1 / r ** 2), c * 3 * nu * r1 * r2 / r ** 2,
            c * ((1 - 2 * nu) + 3 * nu * r2 * r2 / r ** 2))
    np.testing.assert_allclose(F, want, rtol=1e-14)


def _traction_by_differentiation(x1, x2, k2, nu, mu):
    """-mu [delta d33 g2 + d_ab g2 + (4/k2^2) d_ab33 (g2 - g1)] at (x1, x2, 0) by mpmath.diff."""
    k1 = k2 * mp.sqrt((1 - 2 * mp.mpf(nu)) / (2 * (1 - mp.mpf(nu))))

    def g(k):
        return lambda a, b, c: mp.exp(-1j * k * mp.sqrt(a * a + b * b + c * c)) / (
            4 * mp.pi * mp.sqrt(a * a + b * b + c * c))

    g2, h = g(k2), (lambda a, b, c: g(k2)(a, b, c) - g(k1)(a, b, c))
    p = (mp.mpf(x1), mp.mpf(x2), mp.mpf(0))
    d33 = mp.diff(g2, p, (0, 0, 2))
    F = {}
    for (a, b), o in {(1, 1): (2, 0), (1, 2): (1, 1), (2, 2): (0, 2)}.items():
        F[a, b] = -mu * ((d33 if a == b else 0) + mp.diff(g2, p, o + (0,))
                         + 4 / k2 ** 2 * mp.diff(h, p, o + (2,)))
    return np.array([complex(F[1, 1]), complex(F[1, 2]), complex(F[2, 2])])


@pytest.mark.parametrize("k2r", [0.3, 2.0, 7.0])
def test_derivation_by_numerical_differentiation(k2r):
    k2, mu, nu = 1.7, 1.3, 0.3
    g = wave_ratio(nu)
    A0, B0 = static_coefficients(nu)
    for theta in (0.0, 0.7, 2.3):
        r = k2r / k2
        r1, r2 = r * np.cos(theta), r * np.sin(theta)
        with mp.workdps(30):
            want = _traction_by_differentiation(r1, r2, k2, nu, mu)
        got = np.array(static_kernel(r1, r2, mu, nu)) + np.array(dynamic_remainder(r1, r2, k2, g, mu))
        assert np.abs(got - want).max() <= DERIV_TOL * np.abs(want).max()


def test_seed_misprint():
    nu = 0.25
    g = wave_ratio(nu)
    # the printed series is a different function (it lacks our n = 2 term gamma^4 z2^2/2 and adds n = 3)
    x = np.array([0.1, 0.5, 2.0])
    ours = dynamic_coefficients(x, g)[1]
    assert (_rel(seed_printed_dB(x, g), ours) > 1e-2).all()
    # Im G is smooth (Im g = -sin(kR)/(4 pi R)), so Im F -> const * delta as r -> 0; from the sine series:
    # Im F(0) = -mu k2^3 (3 + 2 gamma^5)/(30 pi) delta.  In r^3 F that is the r^3 term: Im dA/(k2r)^3 ->
    # -(2/5 + 4 gamma^5/15), Im dB/(k2r)^3 -> 0.  The printed series gives Im dB/(k2r)^3 -> -4 gamma^5/15,
    # a direction-dependent O(r^0) term mu/(4 pi) k2^3 (-4 gamma^5/15) r^r^, not smooth at r = 0.
    x = np.array([1e-4, 1e-3])
    dA, dB = dynamic_coefficients(x, g)
    np.testing.assert_allclose(dA.imag / x ** 3, -(2 / 5 + 4 * g ** 5 / 15), rtol=1e-5)
    assert np.all(np.abs(dB.imag / x ** 3) <= x)  # ours: Im dB = O((k2r)^5)
    np.testing.assert_allclose(seed_printed_dB(x, g).imag / x ** 3, -4 * g ** 5 / 15, rtol=1e-5)
    k2, mu, r = 2.0, 1.5, 1e-4
    for th in (0.0, 1.0):
        dF = dynamic_remainder(r * np.cos(th), r * np.sin(th), k2, g, mu)
        want = -mu * k2 ** 3 * (3 + 2 * g ** 5) / (30 * np.pi)
        np.testing.assert_allclose(np.imag(dF), [want, 0.0, want], rtol=1e-6, atol=1e-6 * abs(want))


def test_shapes_and_zero():
    g = wave_ratio(0.3)
    x = np.array([[0.0, 1e-3, 1.0], [2.5, 10.0, 0.0]])
    for method in ("series", "closed", "hybrid"):
        dA, dB = dynamic_coefficients(x, g, method=method)
        assert dA.shape == dB.shape == x.shape and dA.dtype == complex
        assert dA[0, 0] == 0 and dB[1, 2] == 0
        assert np.all(np.isfinite(dA)) and np.all(np.isfinite(dB))
    assert dynamic_coefficients(0.0, g)[0].shape == ()
    r1, r2 = np.linspace(0.1, 1.0, 6).reshape(2, 3), np.full((2, 3), -0.2)
    for F in (static_kernel(r1, r2, 1.0, 0.3), dynamic_remainder(r1, r2, 3.0, g, 1.0, method="series")):
        assert len(F) == 3 and all(f.shape == (2, 3) for f in F)
    with pytest.raises(ValueError):
        dynamic_coefficients(x, g, method="taylor")
