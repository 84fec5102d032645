"""Tests of bie_mpi.bem.mesh: area, orientation, conformity, mirroring, front_foot, band geometry, MeshError."""
import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from bie_mpi.bem.mesh import (MeshError, build_quarter, front_arclength_params, front_foot, front_point,
                          full_from_quarter, perimeter)

# (aspect b/a, n_front) pairs of small meshes; a/b = 2 needs n_front >= 176 with 4 band rings.
MESHES = [(1.0, 64), (1.0, 128), (0.7, 128), (0.5, 192)]
# Vertices closer than this (units of a) are the same mesh node (coordinates come from the same
# formulas, so shared nodes agree to rounding; elements are >= ~1e-2 a).
NODE_TOL = 1e-9
# A point is "on" a line / the ellipse if within this (rounding of cos/sin and of the curve maps).
ON_CURVE_TOL = 1e-9
# Inscribed polygons miss the area of the circular segments: error ~ C h²; halving h should divide
# it by ~4. Accept a measured ratio in [3, 5] (measured 4.00 (penny) and 3.9 (a/b = 2)).
AREA_RATIO_RANGE = (3.0, 5.0)
# ... and the error itself must be below this multiple of h² (measured C ≈ 0.3 for both aspects).
AREA_H2_FACTOR = 1.0
# Mirror images: exact sign flips, so only rounding of the area/centroid formula differs.
MIRROR_TOL = 1e-13
# front_foot vs dense-sampled + polished nearest point: Newton converges to machine precision; the
# polish (bounded Brent) to ~1e-10 in β; distances to ~1e-12.
FOOT_D_TOL = 1e-9
FOOT_BETA_TOL = 1e-6
# Band centroid distance vs (k + ½) w: element curvature shifts the centroid by O(w²/R); measured
# <= 0.0048 w on these meshes; 2 % of w bounds it.
BAND_DIST_TOL = 0.02


def shoelace(poly):
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def node_ids(mesh):
    """Integer id of every (element, vertex slot): vertices within NODE_TOL share an id."""
    pts = mesh.verts.reshape(-1, 2)
    tree = cKDTree(pts)
    ids = np.array([min(g) for g in tree.query_ball_point(pts, NODE_TOL)])
    return ids.reshape(mesh.verts.shape[:2])


def element_edges(mesh):
    """Directed edges (i, j) of every element, padding (repeated vertex) removed."""
    ids = node_ids(mesh)
    edges = []
    for e, row in enumerate(ids):
        keep = np.concatenate([[True], row[1:] != row[:-1]])
        cyc = list(row[keep])
        if len(cyc) > 1 and cyc[0] == cyc[-1]:
            cyc.pop()
        assert len(set(cyc)) == len(cyc), f"element {e} visits a node twice: {cyc}"
        assert len(cyc) >= 3, f"element {e} has fewer than 3 distinct vertices"
        edges.append([(cyc[k], cyc[(k + 1) % len(cyc)]) for k in range(len(cyc))])
    return edges, mesh.verts.reshape(-1, 2)


@pytest.fixture(scope="module", params=[m + (g,) for m in MESHES for g in (0.0, 1.0)],
                ids=lambda p: f"aspect{p[0]}-nf{p[1]}-grading{p[2]:g}")
def quarter(request):
    aspect, nf, grading = request.param
    return build_quarter(aspect, nf, 4, 1.0, grading=grading)


# --- area --------------------------------------------------------------------------------------

@pytest.mark.parametrize("aspect,nfs", [(1.0, (64, 128)), (0.5, (192, 384))])
def test_area_converges_like_h2(aspect, nfs):
    exact = np.pi * aspect / 4
    errors, hs = [], []
    for nf in nfs:
        q = build_quarter(aspect, nf, 4, 1.0)
        own = sum(shoelace(p) for p in q.verts)
        assert own == pytest.approx(q.areas.sum(), rel=1e-13)
        errors.append(abs(q.areas.sum() - exact))
        hs.append(perimeter(aspect) / nf)
    for e, h in zip(errors, hs):
        assert e < AREA_H2_FACTOR * h * h
    ratio = errors[0] / errors[1]
    assert AREA_RATIO_RANGE[0] <= ratio <= AREA_RATIO_RANGE[1], ratio


def test_perimeter_penny_and_ellipse():
    from scipy.special import ellipe
    assert perimeter(1.0) == pytest.approx(2 * np.pi, rel=1e-9)
    assert perimeter(0.5) == pytest.approx(4 * ellipe(1 - 0.25), rel=1e-9)


# --- orientation and conformity ----------------------------------------------------------------

def test_every_polygon_ccw(quarter):
    own = np.array([shoelace(p) for p in quarter.verts])
    assert np.all(own > 0)
    assert np.all(quarter.areas > 0)
    np.testing.assert_allclose(quarter.areas, own, rtol=1e-12)


def _check_conforming(mesh, boundary_ok):
    edges, pts = element_edges(mesh)
    count = {}
    for e, es in enumerate(edges):
        for (i, j) in es:
            count.setdefault((i, j), []).append(e)
    for (i, j), owners in count.items():
        assert len(owners) == 1, f"edge {(i, j)} appears twice with the same orientation: {owners}"
        back = count.get((j, i))
        if back is None:
            p, q = pts[i], pts[j]
            assert boundary_ok(p, q), f"boundary edge {p} -> {q} of element {owners[0]} is not on the crack boundary"
        else:
            assert back[0] != owners[0]


def _on_ellipse(p, aspect):
    return abs(p[0] ** 2 + (p[1] / aspect) ** 2 - 1.0) < ON_CURVE_TOL


def test_quarter_conforming(quarter):
    asp = quarter.aspect

    def boundary_ok(p, q):
        return ((abs(p[0]) < ON_CURVE_TOL and abs(q[0]) < ON_CURVE_TOL)
                or (abs(p[1]) < ON_CURVE_TOL and abs(q[1]) < ON_CURVE_TOL)
                or (_on_ellipse(p, asp) and _on_ellipse(q, asp)))
    _check_conforming(quarter, boundary_ok)


def test_full_mesh_conforming_boundary_is_the_front(quarter):
    full = full_from_quarter(quarter)
    _check_conforming(full, lambda p, q: _on_ellipse(p, full.aspect) and _on_ellipse(q, full.aspect))


def test_quarter_covers_first_quadrant_only(quarter):
    v = quarter.verts.reshape(-1, 2)
    assert v.min() >= -ON_CURVE_TOL
    assert np.all(v[:, 0] ** 2 + (v[:, 1] / quarter.aspect) ** 2 <= 1 + ON_CURVE_TOL)


# --- mirroring ---------------------------------------------------------------------------------

def test_full_from_quarter_images(quarter):
    full = full_from_quarter(quarter)
    n = quarter.n
    assert full.n == 4 * n and not full.quarter
    signs = [(1, 1), (-1, 1), (-1, -1), (1, -1)]
    for s, (sx, sy) in enumerate(signs):
        sl = slice(s * n, (s + 1) * n)
        np.testing.assert_allclose(full.areas[sl], quarter.areas, rtol=MIRROR_TOL)
        np.testing.assert_allclose(full.centroids[sl], quarter.centroids * np.array([sx, sy]), atol=MIRROR_TOL)
        np.testing.assert_array_equal(full.ring[sl], quarter.ring)
        np.testing.assert_array_equal(full.station[sl], quarter.station)
    own = np.array([shoelace(p) for p in full.verts])
    assert np.all(own > 0), "a mirrored element is clockwise"
    assert full.areas.sum() == pytest.approx(4 * quarter.areas.sum(), rel=1e-13)


def test_mirror_keeps_padding_at_the_end(quarter):
    full = full_from_quarter(quarter)
    for p in full.verts:
        d = np.any(np.abs(np.diff(p, axis=0)) > 0, axis=1)
        # once the padding (zero-length steps) starts, it continues to the end
        if not d.all():
            first = np.argmin(d)
            assert not d[first:].any()


# --- front_foot --------------------------------------------------------------------------------

def brute_foot(points, aspect, n=200001):
    """Nearest front point by dense sampling of the whole ellipse, polished by bounded Brent."""
    beta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    X = np.stack([np.cos(beta), aspect * np.sin(beta)], axis=1)
    _, idx = cKDTree(X).query(points)
    step = 2 * np.pi / n
    d_out, b_out = [], []
    for p, i in zip(points, idx):
        f = lambda b: np.hypot(p[0] - np.cos(b), p[1] - aspect * np.sin(b))
        r = minimize_scalar(f, bounds=(beta[i] - 2 * step, beta[i] + 2 * step), method="bounded",
                            options={"xatol": 1e-12})
        d_out.append(r.fun)
        b_out.append(r.x)
    return np.array(d_out), np.mod(np.array(b_out), 2 * np.pi)


def _check_foot(points, aspect):
    d, beta, n = front_foot(points, aspect)
    d_ref, b_ref = brute_foot(points, aspect)
    np.testing.assert_allclose(d, d_ref, atol=FOOT_D_TOL)
    dbeta = np.angle(np.exp(1j * (np.mod(beta, 2 * np.pi) - b_ref)))
    # β is ill-defined only at the penny's centre; keep points away from it
    assert np.abs(dbeta).max() < FOOT_BETA_TOL
    X, nn = front_point(beta, aspect)
    np.testing.assert_allclose(n, nn, atol=1e-12)
    np.testing.assert_allclose(X - d[:, None] * n, points, atol=1e-9)


@pytest.mark.parametrize("aspect", [1.0, 0.7, 0.5])
def test_front_foot_near_front(aspect):
    """Points within the band depth limit 0.45 b²/a of the front (where the solver calls it)."""
    rng = np.random.default_rng(1)
    b = rng.uniform(0, 2 * np.pi, 300)
    x, n = front_point(b, aspect)
    s = rng.uniform(1e-4, 0.45 * aspect ** 2, 300)
    _check_foot(x - s[:, None] * n, aspect)


@pytest.mark.parametrize("aspect", [1.0, 0.7, 0.5])
def test_front_foot_random_interior_points(aspect):
    """Uniform random points anywhere in the crack (docstring: 'nearest front point of each point')."""
    rng = np.random.default_rng(2)
    r = np.sqrt(rng.uniform(0.01, 1, 300))
    th = rng.uniform(0, 2 * np.pi, 300)
    pts = np.stack([r * np.cos(th), aspect * r * np.sin(th)], axis=1)
    _check_foot(pts, aspect)


# --- band --------------------------------------------------------------------------------------

def test_band_ring_distances(quarter):
    band = quarter.station >= 0
    assert set(np.unique(quarter.ring[band])) == set(range(quarter.band_rings))
    d, _, _ = front_foot(quarter.centroids[band], quarter.aspect)
    k = quarter.ring[band]
    dev = np.abs(d - (k + 0.5) * quarter.w) / quarter.w
    assert dev.max() < BAND_DIST_TOL
    # every ring of the band holds one element per front station (n_front/4 in the quadrant)
    for r in range(quarter.band_rings):
        st = np.sort(quarter.station[band & (quarter.ring == r)])
        np.testing.assert_array_equal(st, np.arange(len(st)))
    # the front ring has n_front/4 elements: w = perimeter/n_front
    assert quarter.w == pytest.approx(perimeter(quarter.aspect) / (4 * np.sum(band & (quarter.ring == 0))))


def test_band_too_deep():
    with pytest.raises(MeshError) as info:
        build_quarter(0.5, 64, 8, 1.0)
    msg = str(info.value)
    assert msg.startswith("mesh.band_rings = 8")
    assert "mesh.n_front >=" in msg and "\n" not in msg


def test_band_too_deep_suggestion_is_tight():
    """The suggested n_front builds; the next smaller multiple of 4 does not."""
    with pytest.raises(MeshError) as info:
        build_quarter(0.5, 64, 8, 1.0)
    need = int(str(info.value).split("mesh.n_front >= ")[1].split()[0])
    assert need % 4 == 0
    build_quarter(0.5, need, 8, 1.0)
    with pytest.raises(MeshError):
        build_quarter(0.5, need - 4, 8, 1.0)


def test_bad_aspect():
    with pytest.raises(MeshError):
        build_quarter(1.5, 64, 4, 1.0)


# --- curvature grading of the front pieces -------------------------------------------------------

def test_grading_is_void_on_a_penny():
    """κ is constant on a circle: every grading exponent gives the same mesh."""
    a, b = build_quarter(1.0, 64, 4, 1.0, grading=0.0), build_quarter(1.0, 64, 4, 1.0, grading=1.0)
    assert np.array_equal(a.verts, b.verts)


@pytest.mark.parametrize("grading", [0.0, 0.5, 1.0])
def test_front_pieces_follow_curvature(grading):
    """Front piece lengths ∝ κ^−α: on a/b = 2, κ(β=0)/κ(90°) = (a/b)³ = 8 (a/b² against b/a²)."""
    beta = front_arclength_params(64, 0.5, grading=grading)
    x, _ = front_point(beta, 0.5)
    length = np.linalg.norm(np.diff(x, axis=0), axis=1)
    assert length[-1] / length[0] == pytest.approx(8.0 ** grading, rel=0.03)


@pytest.mark.parametrize("aspect", [1.0, 0.5])
def test_split_band_keeps_the_interior(aspect):
    """interior_ratio decouples the interior from the ring width: two rings of half the width (the front ring
    split) have the one-ring mesh's interior element for element, the band's area in two rings, and as many
    elements more as the front has pieces; without it the interior follows the ring width."""
    one = build_quarter(aspect, 72, 1, 1.0)
    split = build_quarter(aspect, 72, 2, 0.5, interior_ratio=1.0)
    inner_one, inner_split = one.ring >= 1, split.ring >= 2
    np.testing.assert_allclose(split.centroids[inner_split], one.centroids[inner_one], atol=NODE_TOL)
    np.testing.assert_allclose(split.areas[split.ring < 2].sum(), one.areas[one.ring < 1].sum(), rtol=1e-12)
    assert len(split.areas) == len(one.areas) + 18
    assert np.all(split.station[split.ring < 2] >= 0) and np.all(split.station[inner_split] == -1)
    assert len(build_quarter(aspect, 72, 2, 0.5).areas) > 2 * len(split.areas)
