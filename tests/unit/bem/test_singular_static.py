"""Tests of bie_mpi.bem.singular.static_integrals (the finite parts) against independent evaluations,
and the seed's App. B contour formulas.

References: exact values (square, rectangle), adaptive scipy quadrature of the finite part's polar form
-int u_a u_b / R(th) dth (R from ray-polygon intersection, breakpoints at vertex angles), scipy dblquad
for ordinary integrals, tensor Gauss-Legendre for smooth integrands.  Tolerances: 1e-12 relative where
both sides are closed forms or rounding-limited sums; 1e-10 against adaptive quad (epsabs/epsrel 1e-13).
"""
import numpy as np
import pytest
from scipy import integrate

from bie_mpi.bem.singular import static_integrals
from polygons import NONCONVEX, PENTAGON, SQRT2, TRIANGLE, square


def fp(x, poly):
    """static_integrals for one point and one polygon: array (S, M11, M12, M22)."""
    return np.array([v[0, 0] for v in static_integrals(np.asarray(x, float)[None], poly[None])])


def ray_length(x, poly, th):
    """Distance from x (inside a convex polygon) to its boundary along direction th."""
    u = np.array([np.cos(th), np.sin(th)])
    best = np.inf
    for p, q in zip(poly, np.roll(poly, -1, axis=0)):
        e, a = q - p, p - x
        den = u[0] * e[1] - u[1] * e[0]
        if abs(den) < 1e-300:
            continue
        R = (a[0] * e[1] - a[1] * e[0]) / den
        sig = (a[0] * u[1] - a[1] * u[0]) / den
        if R > 0 and -1e-14 <= sig <= 1 + 1e-14:
            best = min(best, R)
    return best


def sectors(x, poly):
    """Vertex angles about x, increasing, spanning 2 pi."""
    ang = np.sort(np.arctan2(poly[:, 1] - x[1], poly[:, 0] - x[0]))
    return np.append(ang, ang[0] + 2 * np.pi)


def fp_theta(x, poly):
    """(S, M11, M12, M22) = -int (1, u1^2, u1 u2, u2^2) / R(th) dth by adaptive quad on each sector."""
    x = np.asarray(x, float)
    ang = sectors(x, poly)
    fs = [lambda th: 1.0, lambda th: np.cos(th) ** 2, lambda th: np.cos(th) * np.sin(th), lambda th: np.sin(th) ** 2]
    return np.array([-sum(integrate.quad(lambda th: f(th) / ray_length(x, poly, th), a, b,
                                         epsabs=1e-13, epsrel=1e-13, limit=200)[0]
                          for a, b in zip(ang[:-1], ang[1:])) for f in fs])


def integrands(x):
    """(r^-3, r1^2 r^-5, r1 r2 r^-5, r2^2 r^-5) at y, r = y - x."""
    def f(y1, y2):
        r1, r2 = y1 - x[0], y2 - x[1]
        r2s = r1 * r1 + r2 * r2
        return np.array([r2s ** -1.5, r1 * r1 * r2s ** -2.5, r1 * r2 * r2s ** -2.5, r2 * r2 * r2s ** -2.5])
    return f


def duffy_gauss(x, tri, n=40):
    """Tensor Gauss on the Duffy map y = P0 + u (P1 - P0) + u v (P2 - P1), Jacobian 2 A u (smooth f)."""
    g, w = np.polynomial.legendre.leggauss(n)
    u, v = np.meshgrid(0.5 * (g + 1), 0.5 * (g + 1), indexing="ij")
    wu = np.outer(0.5 * w, 0.5 * w)
    p0, p1, p2 = tri
    y = p0 + u[..., None] * (p1 - p0) + (u * v)[..., None] * (p2 - p1)
    jac = abs(np.cross(p1 - p0, p2 - p0)) * u
    return (integrands(x)(y[..., 0], y[..., 1]) * wu * jac).sum(axis=(1, 2))


def duffy_dblquad(x, tri):
    """Ordinary integrals over a triangle by scipy dblquad on the Duffy square (x outside)."""
    p0, p1, p2 = tri
    jac = abs(np.cross(p1 - p0, p2 - p0))
    f = integrands(x)
    out = []
    for k in range(4):
        def g(v, u):
            y = p0 + u * (p1 - p0) + u * v * (p2 - p1)
            return f(y[0], y[1])[k] * jac * u
        out.append(integrate.dblquad(g, 0, 1, 0, 1, epsabs=1e-13, epsrel=1e-12)[0])
    return np.array(out)


# ---------------------------------------------------------------- static_integrals

@pytest.mark.parametrize("h", [1e-3, 0.37, 1.0, 250.0])
def test_square_exact(h):
    c = np.array([0.3, -1.7])
    S, M11, M12, M22 = fp(c, square(h, c))
    assert S == pytest.approx(-8 * SQRT2 / h, rel=1e-13)
    assert M11 == pytest.approx(-4 * SQRT2 / h, rel=1e-13)
    assert M22 == pytest.approx(-4 * SQRT2 / h, rel=1e-13)
    assert abs(M12) < 1e-13 / h


def test_rectangle_aspect3():
    a, b = 1.5, 0.5  # half sides, aspect 3
    rect = np.array([[-a, -b], [a, -b], [a, b], [-a, b]])
    got = fp([0.0, 0.0], rect)
    # centred: edge sums d int ds/rho^3 = 2c/(d sqrt(c^2 + d^2)) give S = -4 sqrt(a^2 + b^2)/(ab)
    assert got[0] == pytest.approx(-4 * np.hypot(a, b) / (a * b), rel=1e-13)
    assert np.allclose(got, fp_theta([0.0, 0.0], rect), rtol=1e-10, atol=1e-12)
    x = np.array([0.9, -0.2])
    assert np.allclose(fp(x, rect), fp_theta(x, rect), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("x", [None, [0.2, 0.15], [0.9, 0.25]])
def test_triangle_inside_against_theta_quadrature(x):
    x = TRIANGLE.mean(axis=0) if x is None else np.array(x)
    got = fp(x, TRIANGLE)
    assert np.allclose(got, fp_theta(x, TRIANGLE), rtol=1e-10, atol=1e-12)
    assert got[1] + got[3] == pytest.approx(got[0], rel=1e-14)


@pytest.mark.parametrize("x", [[1.2, 1.0], [-0.3, 0.5], [0.7, -0.25]])
def test_triangle_outside_against_dblquad(x):
    x = np.array(x)
    assert np.allclose(fp(x, TRIANGLE), duffy_dblquad(x, TRIANGLE), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("eps", [0.1, 1e-2, 1e-3])
def test_finite_part_by_subtraction(eps):
    """int_{Omega \\ D_eps} (r^-3, r1^2 r^-5) dA - (2 pi, pi)/eps = f.p. (exact once D_eps is inside Omega)."""
    x = TRIANGLE.mean(axis=0)
    ang = sectors(x, TRIANGLE)
    excl = []
    for weight in (lambda th: 1.0, lambda th: np.cos(th) ** 2):
        excl.append(sum(integrate.dblquad(lambda r, th: weight(th) * r ** -2, a, b, eps,
                                          lambda th: ray_length(x, TRIANGLE, th),
                                          epsabs=1e-12, epsrel=1e-12)[0]
                        for a, b in zip(ang[:-1], ang[1:])))
    S, M11 = fp(x, TRIANGLE)[:2]
    assert excl[0] - 2 * np.pi / eps == pytest.approx(S, rel=1e-9)
    assert excl[1] - np.pi / eps == pytest.approx(M11, rel=1e-9)


@pytest.mark.parametrize("x", [[6.0, 2.0], [-3.0, -9.0], [0.5, 20.0]])
def test_far_outside_against_gauss(x):
    x = np.array(x)
    ref = duffy_gauss(x, TRIANGLE)
    assert np.allclose(fp(x, TRIANGLE), ref, rtol=1e-10, atol=1e-12 * ref[0])
    sq = square(1.0, (0.5, 0.5))
    ref = duffy_gauss(x, sq[[0, 1, 2]]) + duffy_gauss(x, sq[[0, 2, 3]])
    assert np.allclose(fp(x, sq), ref, rtol=1e-10, atol=1e-12 * ref[0])


@pytest.mark.parametrize("d", [0.0, 1e-14, 1e-9, -1e-6])
def test_on_edge_line_outside_edge(d):
    """x on (or next to) the line of an edge, beyond it: cancellation-free forms, no threshold."""
    sq = square(1.0, (0.5, 0.5))
    x = np.array([2.0, d])  # line y = 0 of the bottom edge
    got = fp(x, sq)
    ref = duffy_gauss(x, sq[[0, 1, 2]], 60) + duffy_gauss(x, sq[[0, 2, 3]], 60)
    assert np.all(np.isfinite(got))
    assert np.allclose(got, ref, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("whole, pieces, x", [
    (PENTAGON, ([0, 1, 2, 3], [0, 3, 4]), [0.8, 0.2]),    # x in the quadrilateral
    (PENTAGON, ([0, 1, 2, 3], [0, 3, 4]), [0.1, 0.7]),    # x in the triangle
    (NONCONVEX, ([0, 1, 2, 4], [2, 3, 4]), [0.5, 0.5]),   # non-convex, cut at the reflex vertex
    (NONCONVEX, ([0, 1, 2, 4], [2, 3, 4]), [1.1, 0.85]),  # x in the triangle, not in the quad's kernel
])
def test_additivity(whole, pieces, x):
    x = np.array(x)
    split = sum(fp(x, whole[idx]) for idx in pieces)
    assert np.allclose(fp(x, whole), split, rtol=1e-12, atol=1e-12)


def test_padding_and_batch_shapes():
    """Padded elements (last vertex repeated) give the same (P, E) results as each polygon alone."""
    polys = [TRIANGLE, PENTAGON, square(0.5, (2.0, 0.0))]
    V = 7
    verts = np.stack([np.concatenate([p, np.repeat(p[-1:], V - len(p), axis=0)]) for p in polys])
    x = np.array([[0.5, 0.4], [2.1, 0.1], [5.0, -3.0], [0.6, 0.6]])
    got = np.array(static_integrals(x, verts))
    assert got.shape == (4, 4, 3) and np.all(np.isfinite(got))
    for e, p in enumerate(polys):
        alone = np.array(static_integrals(x, p[None]))[..., 0]
        assert np.allclose(got[..., e], alone, rtol=1e-14, atol=1e-14)


# ---------------------------------------------------------------- seed paper App. B

def contour_terms(x, poly, sign=1.0, panels=16, n=30):
    """A[a, b] = oint R_a n_b / r^3 ds and K[a, b, c, k] = oint R_a R_b R_c n_k / r^5 ds, R = sign (x - y),
    n outward; composite Gauss-Legendre (panels x n points) on each edge."""
    g, w = np.polynomial.legendre.leggauss(n)
    sig = ((np.arange(panels)[:, None] + 0.5 * (g + 1)) / panels).ravel()
    ws = np.tile(w, panels) / (2 * panels)
    A = np.zeros((2, 2))
    K = np.zeros((2, 2, 2, 2))
    for p, q in zip(poly, np.roll(poly, -1, axis=0)):
        e = q - p
        L = np.hypot(*e)
        nrm = np.array([e[1], -e[0]]) / L
        R = sign * (x - (p + sig[:, None] * e))
        r = np.hypot(R[:, 0], R[:, 1])
        A += np.einsum("q,qa,b->ab", L * ws / r**3, R, nrm)
        K += np.einsum("q,qa,qb,qc,k->abck", L * ws / r**5, R, R, R, nrm)
    return A, K


def seed_app_b(x, poly, sign=1.0):
    """J_3^{00}, J_5^{11}, J_5^{20}, J_5^{02} as printed in the seed's App. B (R = x - y for sign=+1)."""
    A, K = contour_terms(x, poly, sign=sign)
    J300 = A[0, 0] + A[1, 1]
    J511 = (A[0, 1] + A[1, 0] - K[0, 0, 1, 0] - K[0, 1, 1, 1]) / 5
    J520 = (4 * A[0, 0] + 2 * A[1, 1] - K[0, 0, 0, 0] - K[0, 0, 1, 1]) / 5
    J502 = (4 * A[1, 1] + 2 * A[0, 0] - K[1, 1, 1, 1] - K[0, 1, 1, 0]) / 5
    return np.array([J300, J520, J511, J502])  # ordered as (S, M11, M12, M22)


CASES = [(square(1.0), [0.0, 0.0]), (square(0.4, (1.0, 2.0)), [1.05, 2.1]),
         (TRIANGLE, TRIANGLE.mean(axis=0)), (TRIANGLE, [0.9, 0.25]), (TRIANGLE, [1.5, 1.2])]


@pytest.mark.parametrize("poly, x", CASES)
def test_seed_appendix_b_formulas_hold(poly, x):
    """All four printed App. B contour formulas agree with the finite parts (x inside or outside)."""
    x = np.asarray(x, float)
    ours = fp(x, poly)
    assert np.allclose(seed_app_b(x, poly), ours, rtol=1e-12, atol=1e-12)
    # with R = y - x instead of x - y every term is odd in R: the printed formulas then give -J
    assert np.allclose(seed_app_b(x, poly, sign=-1.0), -ours, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("poly, x", CASES)
def test_contour_identities_behind_app_b(poly, x):
    """M_ab = (delta_ab S + A_ab)/3 (from d_b(R_a/r^3)) and M_ab = B_ab (from div(R R_a R_b/r^5)), R = x - y;
    App. B is (6 M - M)/5 with 6 M = 4 A_aa + 2 A_bb (diagonal), 3(A_12 + A_21) (off-diagonal)."""
    x = np.asarray(x, float)
    S, M11, M12, M22 = fp(x, poly)
    M = np.array([[M11, M12], [M12, M22]])
    A, K = contour_terms(x, poly)
    B = np.einsum("abcc->ab", K)
    assert np.allclose((S * np.eye(2) + A) / 3, M, rtol=1e-12, atol=1e-12)
    assert np.allclose(B, M, rtol=1e-12, atol=1e-12)
    assert A[0, 1] == pytest.approx(A[1, 0], rel=1e-12, abs=1e-12)
