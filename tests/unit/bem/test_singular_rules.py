"""Tests of the quadrature rules of bie_mpi.bem.singular (fan_rule, polar_rule, polygon_area_centroid).

References: the divergence theorem with edge Gauss rules for polynomial moments, and the closed forms
of the corner-rectangle integrals of 1/r and r1^2/r^3.  Tolerances: 1e-12..1e-14 relative where both
sides are exact up to rounding; 1e-10 for the polar rule's Gauss convergence in the angle.
"""
import numpy as np
import pytest

from bie_mpi.bem.singular import fan_rule, polar_rule, polygon_area_centroid, triangle_rule
from polygons import NONCONVEX, PENTAGON, SQRT2, TRIANGLE, square


# ---------------------------------------------------------------- quadrature rules

def monomial_integral(poly, a, b, n=12):
    """int x^a y^b dA = oint x^(a+1) y^b / (a+1) n_x ds (edge Gauss, exact for a + b < 2n - 1)."""
    g, w = np.polynomial.legendre.leggauss(n)
    total = 0.0
    for p, q in zip(poly, np.roll(poly, -1, axis=0)):
        y = p + 0.5 * (g + 1)[:, None] * (q - p)
        total += 0.5 * (q - p)[1] * np.sum(w * y[:, 0] ** (a + 1) * y[:, 1] ** b) / (a + 1)
    return total


@pytest.mark.parametrize("poly", [PENTAGON, NONCONVEX])
@pytest.mark.parametrize("degree, subdivide", [(1, 1), (2, 1), (5, 1), (2, 3), (5, 2)])
def test_fan_rule_exactness(poly, degree, subdivide):
    padded = np.concatenate([poly, poly[-1:], poly[-1:]])[None]
    pts, w = fan_rule(padded, degree, subdivide=subdivide)
    assert pts.shape[:2] == w.shape == (1, 7 * len(triangle_rule(degree, subdivide)[1]))
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            got = np.sum(w[0] * pts[0, :, 0] ** a * pts[0, :, 1] ** b)
            assert got == pytest.approx(monomial_integral(poly, a, b), rel=1e-13, abs=1e-14)
    # not exact one degree higher (the degree is the rule's, not more)
    top = [np.sum(w[0] * pts[0, :, 0] ** a * pts[0, :, 1] ** (degree + 1 - a)) - monomial_integral(poly, a, degree + 1 - a)
           for a in range(degree + 2)]
    assert subdivide > 1 or max(map(abs, top)) > 1e-8


def test_fan_rule_padding_weights_zero():
    padded = np.concatenate([TRIANGLE, np.repeat(TRIANGLE[-1:], 3, axis=0)])[None]
    pts, w = fan_rule(padded, 5)
    assert np.all(w.reshape(6, 7)[2:4] == 0) and np.all(np.isfinite(pts))
    assert w.sum() == pytest.approx(polygon_area_centroid(TRIANGLE[None])[0][0], rel=1e-14)


def test_polygon_area_centroid():
    polys = [PENTAGON, NONCONVEX, TRIANGLE + 100.0]
    verts = np.stack([np.concatenate([p, np.repeat(p[-1:], 6 - len(p), axis=0)]) for p in polys])
    area, cen = polygon_area_centroid(verts)
    for e, p in enumerate(polys):
        A = monomial_integral(p, 0, 0)
        assert area[e] == pytest.approx(A, rel=1e-13)
        assert cen[e] == pytest.approx([monomial_integral(p, 1, 0) / A, monomial_integral(p, 0, 1) / A], rel=1e-12)


def corner_rect_integrals(a, b):
    """Over [0,a]x[0,b] from the corner: int 1/r = a asinh(b/a) + b asinh(a/b), int r1^2/r^3 = b asinh(a/b)."""
    return a * np.arcsinh(b / a) + b * np.arcsinh(a / b), b * np.arcsinh(a / b)


@pytest.mark.parametrize("h, c, n_theta", [(1.0, (0.0, 0.0), 16), (0.3, (0.11, 0.05), 24), (2.0, (0.9, -0.4), 48)])
def test_polar_rule_square(h, c, n_theta):
    """x at c in the square [-h/2, h/2]^2: sum of the four corner rectangles' closed forms, to 1e-10.
    Gauss in th converges geometrically; x near an edge (c = (0.9, -0.4), h = 2) needs more angles
    (relative error 4e-6 / 2e-10 / 6e-15 at 16 / 32 / 48), as sec(th) then has poles near the sector."""
    c = np.array(c)
    sq = np.concatenate([square(h), square(h)[-1:]])[None]  # padded
    pts, w = polar_rule(c[None], sq, n_theta, 2)
    r = pts[0] - c
    rr = np.hypot(r[:, 0], r[:, 1])
    ref1 = ref2 = 0.0
    for ax in (h / 2 - c[0], h / 2 + c[0]):
        for by in (h / 2 - c[1], h / 2 + c[1]):
            i1, i2 = corner_rect_integrals(ax, by)
            ref1, ref2 = ref1 + i1, ref2 + i2
    if np.all(c == 0):
        assert ref1 == pytest.approx(4 * h * np.log(1 + SQRT2), rel=1e-14)
    tol = 1e-10
    assert np.sum(w[0] / rr) == pytest.approx(ref1, rel=tol)
    assert np.sum(w[0] * r[:, 0] ** 2 / rr**3) == pytest.approx(ref2, rel=tol)
    assert np.sum(w[0]) == pytest.approx(h * h, rel=1e-13)


def test_polar_rule_pentagon_polynomials():
    """Smooth integrands: area and first moments exact (n_r >= 2 makes r-polynomials of degree <= 2 exact)."""
    x = np.array([0.5, 0.4])
    pts, w = polar_rule(x[None], PENTAGON[None], 24, 3)
    assert np.sum(w) == pytest.approx(monomial_integral(PENTAGON, 0, 0), rel=1e-12)
    assert np.sum(w * pts[..., 0]) == pytest.approx(monomial_integral(PENTAGON, 1, 0), rel=1e-12)
    assert np.sum(w * pts[..., 1] ** 2) == pytest.approx(monomial_integral(PENTAGON, 0, 2), rel=1e-12)
