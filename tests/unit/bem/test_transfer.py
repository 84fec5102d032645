"""bie_mpi.bem.transfer: fields of one √-weighted mesh at the points of another.

The contact band's meshes (2 rings of half the front piece, bem.mesh) of n_front 48 and 64, both shapes:
every point is found in the element that holds it, the source's fields (a quadratic per element; w times
one for the slip) are reproduced exactly on the other mesh, and on the source's own points both matrices
are the identity.
"""
import numpy as np
import pytest

from bie_mpi.bem import mesh as meshmod, transfer
from bie_mpi.bem.basis import Basis
from bie_mpi.bem.rays import weight

# Rounding of the nodal basis (a 6 × 6 Vandermonde inverse per element, entries O(1)): 1e-12 leaves room.
EXACT_TOL = 1e-11


def band_mesh(aspect, n_front):
    q = meshmod.build_quarter(aspect, n_front, 2, 0.5, 0.0, 1.0)
    return q, Basis(q, 2)


@pytest.fixture(params=[1.0, 0.5], ids=["penny", "ellipse"])
def meshes(request):
    return band_mesh(request.param, 48), band_mesh(request.param, 64)


def field(x):
    """A smooth field that no element's quadratic reproduces (to see that interpolation is not the identity)."""
    return np.cos(3 * x[..., 0]) * np.exp(x[..., 1])


def test_points_are_located_in_their_own_elements(meshes):
    (mesh, basis), _ = meshes
    pts = basis.points.reshape(-1, 2)
    own = np.repeat(np.arange(mesh.n), basis.m)
    assert np.array_equal(transfer.locate(pts, mesh.verts, mesh.centroids), own)


def test_identity_on_the_source_points(meshes):
    (mesh, basis), _ = meshes
    pts = basis.points.reshape(-1, 2)
    eye = np.eye(len(pts))
    assert np.max(np.abs(transfer.traction_matrix(pts, mesh, basis) - eye)) < EXACT_TOL
    assert np.max(np.abs(transfer.slip_matrix(pts, mesh, basis) - eye)) < EXACT_TOL


def test_the_source_space_is_reproduced_on_the_other_mesh(meshes):
    (coarse, cb), (fine, fb) = meshes
    for src, sb, dst in ((coarse, cb, fb), (fine, fb, cb)):
        nodes, targets = sb.points.reshape(-1, 2), dst.points.reshape(-1, 2)
        elem = np.repeat(np.arange(src.n), sb.m)
        centre = src.centroids[elem]
        # a different quadratic in every element, in global coordinates about the element's centre
        c = np.random.default_rng(1).normal(size=(src.n, 6))[elem]
        quad = lambda x, e: np.einsum("pk,pk->p", c[e], np.stack(
            [np.ones(len(x)), x[:, 0], x[:, 1], x[:, 0] ** 2, x[:, 0] * x[:, 1], x[:, 1] ** 2], 1))
        held = transfer.locate(targets, src.verts, src.centroids)
        first = np.searchsorted(elem, held)                      # a node of the element holding each target
        exact = quad(targets - src.centroids[held], first)
        values = quad(nodes - centre, np.arange(len(nodes)))
        t = transfer.traction_matrix(targets, src, sb) @ values
        assert np.max(np.abs(t - exact)) < EXACT_TOL * np.max(np.abs(exact))
        s = transfer.slip_matrix(targets, src, sb) @ (weight(nodes, src.aspect) * values)
        assert np.max(np.abs(s - weight(targets, src.aspect) * exact)) < EXACT_TOL * np.max(np.abs(exact))


def test_interpolation_error_falls_with_the_source_mesh():
    """A smooth field through the coarse and the fine mesh's quadratics onto a third mesh: third order."""
    targets = band_mesh(1.0, 40)[1].points.reshape(-1, 2)
    errs = []
    for n in (24, 48):
        mesh, basis = band_mesh(1.0, n)
        t = transfer.traction_matrix(targets, mesh, basis) @ field(basis.points.reshape(-1, 2))
        errs.append(np.max(np.abs(t - field(targets))))
    assert errs[1] < errs[0] / 4          # h³ gives /8; the curved front elements' reach keeps it above /4


def test_expand_acts_on_each_component():
    m = np.array([[1.0, 2.0], [3.0, 4.0]])
    v = np.array([[1.0, 10.0], [2.0, 20.0]])                     # (points, components)
    assert np.array_equal((transfer.expand(m) @ v.reshape(-1)).reshape(2, 2), m @ v)


@pytest.mark.parametrize("aspect", [1.0, 0.5], ids=["penny", "ellipse"])
def test_the_slip_fit_reproduces_the_coarse_slip_space(aspect):
    """slip_fit_matrix from a mesh of 1.5 × the n_front (config.schema.LIFT_MIN_RATIO) to the coarse one's nodal
    slip: exact on the coarse slip space (S⁺S = I); on the coarse mesh's own points it is the identity."""
    (coarse, cb), (fine, fb) = band_mesh(aspect, 48), band_mesh(aspect, 72)
    fit = transfer.slip_fit_matrix(fb.points.reshape(-1, 2), coarse, cb)
    spread = transfer.slip_matrix(fb.points.reshape(-1, 2), coarse, cb)
    assert np.max(np.abs(fit @ spread - np.eye(coarse.n * cb.m))) < EXACT_TOL
    own = cb.points.reshape(-1, 2)
    assert np.max(np.abs(transfer.slip_fit_matrix(own, coarse, cb) - np.eye(len(own)))) < EXACT_TOL


def test_the_slip_fit_refuses_too_few_points():
    """From the penny's n_front 64 to 48 (1.33 ×) an element of the coarse mesh holds 5 of the finer mesh's points,
    fewer than its 6 functions: refused, not a fit that silently loses part of the coarse space."""
    (coarse, cb), (fine, fb) = band_mesh(1.0, 48), band_mesh(1.0, 64)
    with pytest.raises(ValueError, match="do not determine"):
        transfer.slip_fit_matrix(fb.points.reshape(-1, 2), coarse, cb)
