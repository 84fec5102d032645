"""bie_mpi.bem.operator.Operator: block shape and row chunking, the quarter-symmetry fold against the
full crack, real static blocks, symmetry and far-field reciprocity, impedance, load and elements per
wavelength (small meshes: penny and a/b = 1/0.7 at n_front 64 with 2 band rings)."""
import numpy as np
import pytest

from bie_mpi.bem import mesh as meshmod
from bie_mpi.bem import operator as opmod
from bie_mpi.bem.operator import Operator
from bie_mpi.bem.singular import polygon_area_centroid
from bie_mpi.config import build_case

NU = 0.25
MESH = {"n_front": 64, "band_rings": 2}
# The fold sums the same four image integrals as the full block, in the same order for the static part
# (measured: identical) and within rounding for the dynamic one (measured 3e-16 of max|H|).
FOLD_TOL = 1e-13
# Congruent, centrally symmetric elements: H[p, q] and H[q, p] integrate the same even kernel over the
# same shape (the static part in closed form, the remainder by rules that are centrally symmetric), so
# H = Hᵀ to rounding (measured 4e-16 of max|H|, 1e-14 with the closed-form kernel).
SYMMETRY_TOL = 1e-13
# Far-field reciprocity on the crack's unequal elements, static: H[p, q]/A_q is the mean of F over
# element q seen from the centroid of p, so H[p, q] A_p − H[q, p]ᵀ A_q = O((L/d)²) relative (L the
# larger element diameter, d the centroid distance): measured ≤ 0.31 (L/d)² for d > 2L; bound 0.5.
RECIPROCITY_C = 0.5
FAR = 2.0
DYNAMIC_IMAG = 1e-8


def _mesh(aspect, symmetry="quarter"):
    return meshmod.build(build_case(aspect, 0.0, mesh=MESH, solver={"symmetry": symmetry}))


def _square_grid(nx, ny, h):
    """A whole-plane "mesh" of nx × ny congruent squares of side h (Operator needs only the geometry)."""
    verts = np.array([[[i * h, j * h], [(i + 1) * h, j * h], [(i + 1) * h, (j + 1) * h], [i * h, (j + 1) * h]]
                      for i in range(nx) for j in range(ny)], dtype=float)
    areas, centroids = polygon_area_centroid(verts)
    n = len(verts)
    return meshmod.Mesh(verts, centroids, areas, np.zeros(n, int), -np.ones(n, int), 1.0, h, 2, quarter=False)


@pytest.mark.parametrize("symmetry", ["quarter", "full"])
@pytest.mark.parametrize("lo, hi", [(0, None), (3, 17), (40, 41)])
def test_block_shape(symmetry, lo, hi):
    mesh = _mesh(1.0, symmetry)
    hi = mesh.n if hi is None else hi
    for k2a in (0.0, 1.5):
        b = Operator(mesh, k2a, NU).block(lo, hi)
        assert b.shape == (2 * (hi - lo), 2 * mesh.n) and b.dtype == complex
        assert np.all(np.isfinite(b))


@pytest.mark.parametrize("k2a", [0.0, 1.5])
def test_rows_in_chunks_equal_rows_at_once(monkeypatch, k2a):
    """ROW_CHUNK only bounds the temporaries: rows computed in chunks of 7 (boundaries inside every
    sub-block) equal the rows computed in one chunk, bit for bit, and a sub-block equals those rows."""
    mesh = _mesh(0.7)
    monkeypatch.setattr(opmod, "ROW_CHUNK", mesh.n)
    whole = Operator(mesh, k2a, NU).block(0, mesh.n)
    monkeypatch.setattr(opmod, "ROW_CHUNK", 7)
    chunked = Operator(mesh, k2a, NU).block(0, mesh.n)
    sub = Operator(mesh, k2a, NU).block(5, 20)
    np.testing.assert_array_equal(chunked, whole)
    np.testing.assert_array_equal(sub, whole[10:40])


@pytest.mark.parametrize("aspect", [1.0, 0.7])
@pytest.mark.parametrize("k2a", [0.0, 1.5])
def test_quarter_fold_is_the_full_operator_over_the_images(aspect, k2a):
    """H_q[p, j, α, β] = Σ_s σ_β(s) H[p, s·n_q + j, α, β] (mesh.IMAGE_SIGNS), rows p of the first quadrant."""
    quarter, full = _mesh(aspect), _mesh(aspect, "full")
    n = quarter.n
    assert full.n == 4 * n
    np.testing.assert_array_equal(full.centroids[:n], quarter.centroids)
    lo, hi = 2, n - 3
    hq = Operator(quarter, k2a, NU).block(lo, hi)
    hf = Operator(full, k2a, NU).block(lo, hi).reshape(2 * (hi - lo), 4, n, 2)
    folded = np.einsum("rsjb,sb->rjb", hf, meshmod.IMAGE_SIGNS).reshape(hq.shape)
    assert np.abs(folded - hq).max() <= FOLD_TOL * np.abs(hq).max()
    # the fold matters: without the signs the odd component (Δu2) would not match
    unsigned = hf.sum(axis=1).reshape(hq.shape)
    assert np.abs(unsigned - hq).max() > 1e3 * FOLD_TOL * np.abs(hq).max()


@pytest.mark.parametrize("symmetry", ["quarter", "full"])
def test_static_block_is_real_dynamic_is_not(symmetry):
    """k2a = 0: exactly real (no dynamic remainder added). k2a = 1.5: the remainder's imaginary part
    (radiation) is small against the hypersingular diagonal (measured 3.7e-5 of max|Re H|) but far
    above rounding of a real block (DYNAMIC_IMAG = 1e-8)."""
    mesh = _mesh(0.7, symmetry)
    static = Operator(mesh, 0.0, NU).block(0, mesh.n)
    assert np.all(static.imag == 0)
    dynamic = Operator(mesh, 1.5, NU).block(0, mesh.n)
    assert np.abs(dynamic.imag).max() > DYNAMIC_IMAG * np.abs(dynamic.real).max()


@pytest.mark.parametrize("kernel", ["hybrid", "closed"])
@pytest.mark.parametrize("k2a", [0.0, 2.0])
def test_symmetric_on_congruent_elements(k2a, kernel):
    """On congruent squares H = Hᵀ. near_factor 2.5: no centroid distance equals 2.5 diameters (2.5·√2 h),
    so no pair sits on the near-field switch, where one direction would take the refined rule and the
    other the centroid rule (with the default 3: distance 3√2 h, and H − Hᵀ shows the rule's error)."""
    mesh = _square_grid(6, 5, 0.1)
    h = Operator(mesh, k2a, NU, kernel=kernel, near_factor=2.5).block(0, mesh.n)
    assert np.abs(h - h.T).max() <= SYMMETRY_TOL * np.abs(h).max()


def test_static_far_field_reciprocity_on_the_crack_mesh():
    """Unequal elements: H[p, q] A_p ≈ H[q, p]ᵀ A_q to O((L/d)²), per element pair with d > 2L (the
    pairing H[p, q] A_q ≈ H[q, p]ᵀ A_p does not hold: it is off by the area ratio)."""
    mesh = _mesh(0.7, "full")
    n = mesh.n
    h = Operator(mesh, 0.0, NU).block(0, n).reshape(n, 2, n, 2).real
    weighted = h * mesh.areas[:, None, None, None]               # H[p, q] A_p
    swapped = weighted.transpose(2, 3, 0, 1)                      # H[q, p]ᵀ A_q
    rel = np.abs(weighted - swapped).max(axis=(1, 3)) / np.abs(weighted).max(axis=(1, 3))
    diam = 2 * np.linalg.norm(mesh.verts - mesh.centroids[:, None, :], axis=2).max(axis=1)
    L = np.maximum(diam[:, None], diam[None, :])
    d = np.linalg.norm(mesh.centroids[:, None] - mesh.centroids[None], axis=2)
    far = d > FAR * L
    assert far.sum() > n * n / 2
    assert np.all(rel[far] <= RECIPROCITY_C * (L[far] / d[far]) ** 2), (rel[far] * (d[far] / L[far]) ** 2).max()


@pytest.mark.parametrize("k2a", [0.0, 0.3, 7.5])
def test_impedance_load_and_points_per_wavelength(k2a):
    mesh = _mesh(1.0)
    op = Operator(mesh, k2a, NU)
    assert op.impedance() == 0.5j * k2a
    assert op.points_per_wavelength() == mesh.points_per_wavelength(k2a)
    if k2a == 0:
        assert op.points_per_wavelength() == np.inf
    else:
        assert op.points_per_wavelength() == pytest.approx(2 * np.pi / (k2a * mesh.h), rel=1e-15)
    for tau in (1.0, 2.5):
        rhs = op.load(tau)
        assert rhs.shape == (2 * mesh.n,) and rhs.dtype == complex
        assert np.all(rhs[0::2] == tau) and np.all(rhs[1::2] == 0)
    np.testing.assert_array_equal(op.load(), op.load(1.0))
