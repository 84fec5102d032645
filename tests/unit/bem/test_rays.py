"""bie_mpi.bem.rays: the closed-form radial integrals against mpmath, the curved elements' areas, the
element rule, and finite parts over an element against an independent adaptive quadrature."""
import numpy as np
import pytest
from mpmath import mp, mpf, quad, sqrt, log

from bie_mpi.bem import mesh as meshmod, rays
from bie_mpi.bem.basis import Basis
from bie_mpi.bem.weighted_operator import NEAR_T
from bie_mpi.bem.singular import fan_rule

# The closed forms cancel O(R) terms down to O(R²) (J0) near short rays: a few digits of the 16.
RADIAL_TOL = 1e-12
# Finite part over one element, 24 sinh-clustered nodes per edge against 1500 plain Gauss nodes: measured
# 7.7e-8 (a collocation point of a curved front element), 4.5e-8 (a neighbour's centroid) relative to the
# largest entry; the rest is the √ behaviour of w along the radial edges that end on the front.
ELEMENT_TOL = 2e-7
# ∫ w dA = 2πab/3 by the element rule with 6 × 6 nodes per edge (the rule the fitted rules take their
# moments from): measured error 3.8e-9 (a/b = 2, n_front 48).
RULE_TOL = 1e-8


def _mp_radial(x, e, R, aspect):
    """(J0, J1, J2) by mpmath at 40 digits (the lower limit 1e-20 keeps tanh-sinh off the cancellation at 0)."""
    mp.dps = 40
    X, E, b, Rm = [mpf(v) for v in x], [mpf(v) for v in e], mpf(aspect), mpf(R)
    w = lambda r: sqrt(max(0, 1 - (X[0] + r * E[0]) ** 2 - ((X[1] + r * E[1]) / b) ** 2))
    w0 = w(0)
    w1 = (-(X[0] * E[0]) - X[1] * E[1] / b ** 2) / w0
    lo = mpf("1e-20")
    J0 = quad(lambda r: (w(r) - w0 - w1 * r) / r ** 2, [lo, Rm]) - w0 / Rm + w1 * log(Rm)
    J1 = quad(lambda r: (w(r) - w0) / r, [lo, Rm]) + w0 * log(Rm)
    J2 = quad(w, [0, Rm])
    return [float(v) for v in (J0, J1, J2)]


@pytest.mark.parametrize("x, e, R, aspect", [
    ((0.3, 0.1), (0.6, 0.8), 0.2, 0.5),          # interior, oblique
    ((0.95, 0.01), (0.0, 1.0), 0.05, 1.0),       # near the front, tangential
    ((0.9, 0.0), (1.0, 0.0), 0.1, 1.0),          # ray ending on the front (w = 0 there)
    ((0.1, 0.45), (-0.6, 0.8), 0.0436, 0.5),     # ellipse, toward the flat side, ending on it
    ((0.0, 0.0), (0.7071067811865476, -0.7071067811865476), 0.004, 0.5),  # short ray at the centre
])
def test_radial_moments_match_mpmath(x, e, R, aspect):
    x, e = np.array(x), np.array(e) / np.linalg.norm(e)
    w0 = np.sqrt(1 - x[0] ** 2 - (x[1] / aspect) ** 2)
    qe = x[0] * e[0] + x[1] * e[1] / aspect ** 2
    se = e[0] ** 2 + (e[1] / aspect) ** 2
    on_front = np.hypot(x[0] + R * e[0], (x[1] + R * e[1]) / aspect) >= 1 - 1e-9
    got = rays.radial_moments(w0, qe, se, R, on_front)
    want = _mp_radial(x, e, R, aspect)
    for g, w in zip(got, want):
        assert abs(g - w) <= RADIAL_TOL * max(1.0, abs(w))


@pytest.mark.parametrize("aspect", [1.0, 0.5])
def test_curved_elements_tile_the_ellipse(aspect):
    """With the front arcs the elements' areas add up to πab exactly (the polygons miss the slivers)."""
    q = meshmod.full_from_quarter(meshmod.build_quarter(aspect, 48, 1, 1.0, 0.0))
    area, _ = rays.Edges(q.verts, aspect).area_centroid()
    assert abs(area.sum() - np.pi * aspect) < 1e-12
    assert q.areas.sum() < np.pi * aspect - 1e-4


def test_element_rule_integrates_w():
    """∫ w dA over the ellipse = 2πab/3, from the element rule (w's √ edge behaviour in its nodes)."""
    aspect = 0.5
    q = meshmod.full_from_quarter(meshmod.build_quarter(aspect, 48, 1, 1.0, 0.0))
    edges = rays.Edges(q.verts, aspect)
    _, wts = rays.element_rule(edges, q.centroids, 6, 6)
    assert abs(wts.sum() - 2 * np.pi * aspect / 3) < RULE_TOL


def test_clustered_boundary_nodes_match_a_dense_rule():
    """f.p.∫_e F_static w L dA with NEAR_T sinh-clustered nodes per edge against 1500 plain Gauss nodes per edge
    (the same closed-form radial integrals, tested above): a collocation point of a curved front element
    (the hypersingular case) and a neighbour's centroid; quadratic L (bem.basis)."""
    aspect, A0, B0 = 0.5, 2.0 / 3.0, 1.0
    q = meshmod.build_quarter(aspect, 48, 1, 1.0, 0.0)
    basis = Basis(q, 2)
    edges = rays.Edges(q.verts, aspect)
    e = int(np.nonzero(q.ring == 0)[0][-2])
    for x in (basis.points[e, 3], q.centroids[e - 1]):
        out = []
        for nt, cluster in ((NEAR_T, True), (1500, False)):
            ray = rays.Rays(edges, x[None], np.array([e]), nt, 1, cluster=cluster)
            out.append(rays.static_finite_part(ray, aspect, A0, B0, basis.lines(ray.x, ray.e, np.array([e])))[0])
        assert np.abs(out[0] - out[1]).max() <= ELEMENT_TOL * np.abs(out[1]).max()


def test_far_element_matches_brute_force():
    """Outside an interior element (no singularity) the ray formula equals a subdivided fan rule."""
    aspect, A0, B0 = 1.0, 2.0 / 3.0, 1.0
    q = meshmod.build_quarter(aspect, 48, 1, 1.0, 0.0)
    edges = rays.Edges(q.verts, aspect)
    e = int(np.nonzero(q.ring == 3)[0][1])
    x = q.centroids[e] + np.array([0.12, 0.05])
    ray = rays.Rays(edges, x[None], np.array([e]), 24, 1)
    got = rays.static_finite_part(ray, aspect, A0, B0)[0, 0]
    pts, w = fan_rule(q.verts[e:e + 1], 5, subdivide=40)
    r = pts[0] - x
    rr = np.hypot(r[:, 0], r[:, 1])
    wy = rays.weight(pts[0], aspect)
    want = [np.sum(w[0] * wy * (A0 + B0 * (r[:, 0] / rr) ** 2) / (4 * np.pi * rr ** 3)),
            np.sum(w[0] * wy * B0 * r[:, 0] * r[:, 1] / rr ** 2 / (4 * np.pi * rr ** 3))]
    assert abs(got[0] - want[0]) <= 1e-9 * abs(want[0])
    assert abs(got[1] - want[1]) <= 1e-9 * abs(want[0])
