"""Polygonal meshes of the elliptical crack x1²/a² + x2²/b² < 1, lengths in units of a.

Layout (one quadrant, then mirrored): the front X(β) = (a cos β, b sin β) is cut into n_front/4
pieces per quadrant, of equal ∫ κ^α ds (κ the front's curvature, α = mesh.front_grading; α = 0:
equal arc lengths). On an ellipse the SIF error at a front point grows with (element size)/(radius
of curvature); α = 1 makes the pieces proportional to the local radius (measured against α = 0 and
1.5: docs/performance.md, "Front grading"). A *band* of `band_rings` rings of width w lies along the
front, bounded by the parallel curves X(β) − d n(β), d = k·w, and by normal rays; its elements are
near-square when w = front element length (front_ratio = 1), and their centroids sit on the front's
normal lines, where the SIF estimator reads Δu. Inside the band, rings interpolate between the band's
inner curve and the segment |x1| ≤ a − b on the major axis (the centre for a penny), with equal
spacing on both axes, and the tangential count halved as the rings shrink.
Neighbouring rings share every vertex of their common curve (elements are polygons, conforming).

The quadrant mesh is mirrored in x1 = 0 and x2 = 0; image s of quadrant element i is full element
s·n_quarter + i, s = 0 (identity), 1 (x1 → −x1), 2 (both), 3 (x2 → −x2).
"""
import functools
from dataclasses import dataclass

import numpy as np

from .singular import polygon_area_centroid

# Largest band thickness as a fraction of the front's smallest radius of curvature b²/a:
# beyond it neighbouring normals converge so fast that the band's elements degenerate.
BAND_CURVATURE_FRACTION = 0.45
# Parameter values closer than this are one vertex when curves of two rings are merged.
MERGE_TOL = 1e-10
# Image s of the quadrant: (sign of x1, sign of x2).
MIRRORS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
# Δu1 is even/even, Δu2 odd/odd in (x1, x2): sign of component β in image s.
IMAGE_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [1.0, 1.0], [1.0, -1.0]])


class MeshError(ValueError):
    """Mesh settings that cannot give a valid mesh; str() is the one-line message."""


@dataclass
class Mesh:
    """Elements of one quadrant (`quarter=True`) or of the whole crack.

    verts (N, V, 2) CCW polygons padded by repeating the last vertex; centroids (N, 2); areas (N,);
    ring (N,) ring index from the front (0 = at the front); station (N,) index of the front piece
    whose normal band holds the element (−1 inside the band); aspect b/a; w band ring width.
    """
    verts: np.ndarray
    centroids: np.ndarray
    areas: np.ndarray
    ring: np.ndarray
    station: np.ndarray
    aspect: float
    w: float
    band_rings: int
    quarter: bool

    @property
    def n(self):
        return len(self.areas)

    @property
    def h(self):
        """The element size √(max element area) (units a)."""
        return float(np.sqrt(self.areas.max()))

    def points_per_wavelength(self, k2a):
        """Elements per shear wavelength 2π/(k2a·h) at wave number k2a (∞ when static); k2a may be an array."""
        k2a = np.asarray(k2a, dtype=float)
        with np.errstate(divide="ignore"):
            ppw = np.where(k2a > 0, 2 * np.pi / (np.where(k2a > 0, k2a, 1.0) * self.h), np.inf)
        return float(ppw) if ppw.ndim == 0 else ppw


def front_point(beta, aspect):
    """X(β) = (cos β, (b/a) sin β) and the unit outward normal n(β)."""
    x = np.stack([np.cos(beta), aspect * np.sin(beta)], axis=-1)
    n = np.stack([aspect * np.cos(beta), np.sin(beta)], axis=-1)
    return x, n / np.linalg.norm(n, axis=-1, keepdims=True)


def front_arclength_params(n_pieces, aspect, beta0=0.0, beta1=np.pi / 2, grading=0.0):
    """n_pieces + 1 values of β cutting the front arc [β0, β1] into pieces of equal ∫ κ^grading ds.

    grading = 0: equal arc lengths; grading = α > 0: piece length ∝ κ^−α, κ(β) = (b/a)/|X'(β)|³ the
    front's curvature (constant on a penny, where every α gives the same cut)."""
    fine = np.linspace(beta0, beta1, 4097)
    speed = np.sqrt(np.sin(fine) ** 2 + (aspect * np.cos(fine)) ** 2)
    weight = speed * (aspect / speed ** 3) ** grading
    s = np.concatenate([[0.0], np.cumsum(0.5 * (weight[1:] + weight[:-1]) * np.diff(fine))])
    return np.interp(np.linspace(0.0, s[-1], n_pieces + 1), s, fine)


@functools.lru_cache(maxsize=64)
def perimeter(aspect):
    """Arc length of the whole front (units of a); kept per aspect (a sweep's spec check asks once per
    task and friction value: 388 times, 0.3 s, for the seed sweep)."""
    beta = np.linspace(0.0, np.pi / 2, 20001)
    speed = np.sqrt(np.sin(beta) ** 2 + (aspect * np.cos(beta)) ** 2)
    return 4.0 * np.trapz(speed, beta)


def _merge(*params):
    p = np.sort(np.concatenate(params))
    keep = np.concatenate([[True], np.diff(p) > MERGE_TOL])
    return p[keep]


def _ring_polygons(outer, inner, division):
    """Polygons between curve functions outer(β), inner(β) for β-pieces of `division`.

    outer/inner are (callable, merged β vertex set); inner callable None means the centre.
    """
    f_out, p_out = outer
    f_in, p_in = inner
    polys = []
    for lo, hi in zip(division[:-1], division[1:]):
        po = p_out[(p_out >= lo - MERGE_TOL) & (p_out <= hi + MERGE_TOL)]
        pts = [f_out(po)]
        if f_in is None:
            pts.append(np.zeros((1, 2)))
        else:
            pi = p_in[(p_in >= lo - MERGE_TOL) & (p_in <= hi + MERGE_TOL)]
            pts.append(f_in(pi[::-1]))
        polys.append(np.concatenate(pts))
    return polys


def min_n_front(aspect, band_rings, front_ratio):
    """The smallest n_front (a multiple of 4) whose band of band_rings rings, each front_ratio × the
    mean front piece wide, stays within BAND_CURVATURE_FRACTION b²/a of the front."""
    limit = BAND_CURVATURE_FRACTION * aspect ** 2
    return int(np.ceil(perimeter(aspect) * front_ratio * band_rings / limit / 4.0)) * 4


def _interior_counts(interior_curve, lams, nq, w):
    """Tangential count per interior ring: halved while its pieces would be shorter than 0.7 w."""
    probe = np.linspace(0, np.pi / 2, 257)
    counts, n = [], nq
    for k in range(len(lams) - 1):
        pts = interior_curve(0.5 * (lams[k] + lams[k + 1]))(probe)
        length = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
        while n > 1 and length / n < 0.7 * w:
            n = (n + 1) // 2
        counts.append(n)
    return counts


def build_quarter(aspect, n_front, band_rings, front_ratio, grading=0.0, interior_ratio=None):
    """The quadrant mesh (x1 > 0, x2 > 0) of the crack with b/a = aspect; front pieces graded by
    curvature with exponent `grading` (front_arclength_params), band ring width front_ratio × the
    mean front piece, interior elements interior_ratio × the mean front piece (default: the ring width)."""
    if not 0 < aspect <= 1:
        raise MeshError(f"crack aspect b/a = {aspect!r}: must be in (0, 1]")
    nq = n_front // 4
    h = perimeter(aspect) / n_front
    w = front_ratio * h
    depth = band_rings * w
    limit = BAND_CURVATURE_FRACTION * aspect ** 2
    if depth > limit:
        need = min_n_front(aspect, band_rings, front_ratio)
        raise MeshError(
            f"mesh.band_rings = {band_rings}: the band ({depth:.3g} a deep) must stay within "
            f"{BAND_CURVATURE_FRACTION} b²/a = {limit:.3g} a; use mesh.n_front >= {need} or fewer band rings")

    def band_curve(d):
        def f(beta):
            x, n = front_point(beta, aspect)
            return x - d * n
        return f

    front_div = front_arclength_params(nq, aspect, grading=grading)
    # Interior: curves (1 − λ) C(β) + λ S(β) between the band's inner curve C and the segment
    # S(β) = ((1 − b/a) cos β, 0) (the centre for a penny): both axes see the same spacing
    # depth_to_S / n_inner ≈ w_inner, so interior elements stay near-square on an ellipse too.
    inner_curve = band_curve(depth)
    seg = 1.0 - aspect

    def interior_curve(lam):
        def f(beta):
            return (1.0 - lam) * inner_curve(beta) + lam * np.stack([seg * np.cos(beta), 0.0 * beta], axis=-1)
        return f

    w_inner = w if interior_ratio is None else interior_ratio * h
    n_inner = max(1, int(round((aspect - depth) / w_inner)))
    lams = np.arange(n_inner + 1) / n_inner
    counts = _interior_counts(interior_curve, lams, nq, w_inner)

    # Rings from the front inward: (curve at its outer side, division).
    curves = [band_curve(k * w) for k in range(band_rings + 1)]
    divisions = [front_div] * band_rings
    for k in range(n_inner):
        last = k + 1 == n_inner
        curves.append(None if (last and seg < MERGE_TOL) else interior_curve(lams[k + 1]))
        divisions.append(front_div if counts[k] == nq else front_arclength_params(counts[k], aspect, grading=grading))
    polys, ring, station = [], [], []
    for r, div in enumerate(divisions):
        outer_set = _merge(div, divisions[r - 1]) if r > 0 else div
        inner_set = _merge(div, divisions[r + 1]) if r + 1 < len(divisions) else div
        ps = _ring_polygons((curves[r], outer_set), (curves[r + 1], inner_set), div)
        polys += ps
        ring += [r] * len(ps)
        station += list(range(len(ps))) if r < band_rings else [-1] * len(ps)
    return _pack(polys, np.array(ring), np.array(station), aspect, w, band_rings, quarter=True)


def _pack(polys, ring, station, aspect, w, band_rings, quarter):
    nv = max(len(p) for p in polys)
    verts = np.array([np.concatenate([p, np.repeat(p[-1:], nv - len(p), axis=0)]) for p in polys])
    areas, centroids = polygon_area_centroid(verts)
    return Mesh(verts, centroids, areas, ring, station, aspect, w, band_rings, quarter)


def mirror(verts, s):
    """Image s of CCW polygons (reflections reverse the vertex order to stay CCW)."""
    sx, sy = MIRRORS[s]
    out = verts * np.array([sx, sy])
    if sx * sy < 0:
        out = out[:, ::-1, :]
        # keep the padding (repeated vertex) at the end: roll the repeated run to the back
        out = np.array([_repad(p) for p in out])
    return out


def _repad(poly):
    keep = np.concatenate([[True], np.any(np.abs(np.diff(poly, axis=0)) > 0, axis=1)])
    p = poly[keep]
    return np.concatenate([p, np.repeat(p[-1:], len(poly) - len(p), axis=0)])


def full_from_quarter(q):
    """The whole-crack mesh: the four images of the quadrant, image-major ordering."""
    verts = np.concatenate([mirror(q.verts, s) for s in range(4)])
    areas, centroids = polygon_area_centroid(verts)
    return Mesh(verts, centroids, areas, np.tile(q.ring, 4), np.tile(q.station, 4), q.aspect, q.w,
                q.band_rings, quarter=False)


def build(case):
    """The mesh a case asks for: the quadrant (symmetry = quarter) or the whole crack."""
    m = case["mesh"]
    q = build_quarter(case["crack"]["b"] / case["crack"]["a"], m["n_front"], m["band_rings"], m["front_ratio"],
                      m["front_grading"], m["interior_ratio"])
    return q if case["solver"]["symmetry"] == "quarter" else full_from_quarter(q)


def front_foot(points, aspect, iterations=30, samples=256):
    """Nearest front point of each point: (distance d (P,), parametric angle β (P,), normal n (P,2)).

    The best of `samples` front points starts Newton on g(β) = (x − X(β))·X'(β) = 0 (deep inside
    an ellipse g has several roots: a single start can land on a far one). Any quadrant.
    """
    x = np.asarray(points, dtype=float)
    grid = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
    Xg = front_point(grid, aspect)[0]
    best = np.argmin(((x[:, None, :] - Xg[None, :, :]) ** 2).sum(axis=2), axis=1)
    beta = grid[best]
    for _ in range(iterations):
        c, s = np.cos(beta), np.sin(beta)
        X = np.stack([c, aspect * s], axis=1)
        dX = np.stack([-s, aspect * c], axis=1)
        g = np.sum((x - X) * dX, axis=1)
        dg = -np.sum(dX * dX, axis=1) - np.sum((x - X) * X, axis=1)
        beta = beta - g / dg
    X, n = front_point(beta, aspect)
    return np.sum((X - x) * n, axis=1), beta, n
