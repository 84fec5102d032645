"""Influence blocks of the √-weighted families (mesh.element = sqrt_constant, sqrt_quadratic): Δu = w·φ.

w(y) = √(1 − y1²/a² − y2²/b²) carries the crack's edge behaviour and φ is a polynomial of degree 0 or
2 per element (bem.basis), so the static solution of the ellipse under uniform shear (Kassir–Sih:
φ constant) lies in the span and φ is smooth up to the front. The front elements are curved (their
outer edge is the front arc: bem.rays.Edges), so the elements tile the ellipse. The unknowns are Δu
at the collocation points y_j, so the rest of the solver (friction, energy, outputs) reads them as
it reads the centroid values of piecewise constants:

    H[p, (e, j), α, β] = −(1/w(y_j)) ∫_{Ω_e} F_αβ(y − x_p) w(y) L_j(y) dy,   x_p the collocation points.

Quadrature, by distance d from x_p to the element's centroid in element diameters:
  d < NEAR_FACTOR (the own element always): rays from x_p (bem.rays), the static radial finite parts
      in closed form, sinh-clustered boundary nodes; the dynamic remainder on rays for d < DYNAMIC_NEAR;
  d < MID_FACTOR: the fine element rule of the static part; beyond: the coarse rules;
element rules are polar about the centroid (w·L_j in their weights), their weights corrected to
integrate the monomials up to a degree as the REFERENCE_RULE does (_fit_moments); the dynamic
remainder's coefficients come from a table (kernels.CoefficientTable); the inner loops are compiled
(bem.compiled). Measured accuracy of these choices: docs/performance.md, "Element families".
"""
import numpy as np

from . import compiled, kernels, mesh as meshmod, rays, singular
from .basis import Basis
from .edge import EdgeClosure
from .operator import Operator

# Element rules (nt boundary nodes per edge, nu radial nodes, moments fitted up to this degree or None),
# (fine within MID_FACTOR diameters, coarse beyond): static 1/r³ part, dynamic remainder (one rule).
STATIC_RULES, DYNAMIC_RULES = ((4, 4, 6), (3, 3, 4)), (None, (2, 2, 3))
REFERENCE_RULE = (6, 6)
MID_FACTOR = 3.0
# Rays from x_p for near pairs: boundary nodes per edge of the static part (radial integrals in
# closed form); boundary × radial nodes of the dynamic remainder, and its near radius (diameters).
NEAR_T, NEAR_FACTOR = 24, 2.0
DYNAMIC_T, DYNAMIC_U, DYNAMIC_NEAR = 8, 6, 1.5
# Rows per chunk: bounds the (rows × elements × rule nodes) temporaries to a few tens of MB.
ROW_CHUNK = 64


class WeightedColumns:
    """One image of the column elements: geometry, element rules with w·L_j in their weights, and the
    scale 1/w at each collocation point (the unknowns are Δu there). Image s > 0 takes the rules of
    image 0 mirrored (`of_image`): w and the mirrored basis L_j(M_s y) are even under M_s, so the
    mirrored nodes with the same weights are a rule of the image element, as accurate."""

    def __init__(self, verts, aspect, basis, dynamic):
        self.edges = rays.Edges(verts, aspect)
        self.centroids = singular.polygon_area_centroid(verts)[1]
        self.diam = 2.0 * np.linalg.norm(verts - self.centroids[:, None, :], axis=2).max(axis=1)
        self.scale = 1.0 / rays.weight(basis.points, aspect)            # (E, M), the same in every image
        elems = np.arange(len(verts))
        ref = _compress(*rays.element_rule(self.edges, self.centroids, *REFERENCE_RULE))
        ref_w = ref[1][..., None] * basis.values(ref[0], elems)

        def rule(spec):
            if spec is None:
                return None
            nt, nu, degree = spec
            pts, wts = _compress(*rays.element_rule(self.edges, self.centroids, nt, nu))
            wts = wts[..., None] * basis.values(pts, elems)
            return pts, _fit_moments(pts, wts, ref[0], ref_w, self.centroids, self.diam, degree)
        self.rules = {"static": [rule(s) for s in STATIC_RULES],
                      "dynamic": [rule(s) for s in DYNAMIC_RULES] if dynamic else []}

    def of_image(self, s, verts):
        """The columns of image s (verts: its mirrored polygons), with this image-0 set's rules mirrored."""
        image = WeightedColumns.__new__(WeightedColumns)
        image.edges = rays.Edges(verts, self.edges.aspect)
        image.centroids = singular.polygon_area_centroid(verts)[1]
        image.diam, image.scale = self.diam, self.scale
        m = np.array(meshmod.MIRRORS[s])
        image.rules = {kind: [None if r is None else (np.ascontiguousarray(r[0] * m), r[1]) for r in rules]
                       for kind, rules in self.rules.items()}
        return image

    @staticmethod
    def whole(quadrant, verts):
        """The columns of the whole crack (bem.mesh.full_from_quarter, image-major verts) from the quadrant's
        columns and their mirrored images: the same rules as the quarter fold uses."""
        nq = len(quadrant.diam)
        parts = [quadrant] + [quadrant.of_image(s, verts[s * nq:(s + 1) * nq]) for s in range(1, 4)]
        full = WeightedColumns.__new__(WeightedColumns)
        full.edges = rays.Edges(verts, quadrant.edges.aspect)
        full.centroids = np.concatenate([c.centroids for c in parts])
        full.diam, full.scale = np.tile(quadrant.diam, 4), np.tile(quadrant.scale, (4, 1))
        full.rules = {kind: [None if r is None else tuple(np.concatenate([c.rules[kind][i][k] for c in parts])
                                                          for k in range(2))
                             for i, r in enumerate(rules)] for kind, rules in quadrant.rules.items()}
        return full


class WeightedOperator(Operator):
    """Operator of the √-weighted families; same interface as bem.operator.Operator, with `n` unknown
    points (M per element) in place of the mesh's elements."""

    @property
    def row_chunk(self):
        return ROW_CHUNK

    def __init__(self, mesh, k2a, nu, basis, near_factor=None, **opts):
        """basis: a bem.basis.Basis of the mesh (or its degree); near_factor: radius of the rays' pairs
        (default NEAR_FACTOR)."""
        super().__init__(mesh, k2a, nu, near_factor=NEAR_FACTOR if near_factor is None else near_factor, **opts)
        self.basis = basis if isinstance(basis, Basis) else Basis(mesh, basis)
        self.m = self.basis.m
        self.points = self.basis.points.reshape(-1, 2)

    @property
    def n(self):
        return self.mesh.n * self.m

    def impedance(self):
        """The edge closure of an unresolved harmonic (bem.edge): per point a 2×2 Z_p (n, 2, 2), the plane-wave
        impedance i k2a/2 corrected by the half-plane response within a wavelength of the front."""
        cache = self.static_cache if self.static_cache is not None else {}
        if "edge" not in cache:                 # geometry only: one per mesh, whatever the harmonic
            cache["edge"] = EdgeClosure(self.points, self.mesh.aspect, self.nu)
        return cache["edge"].impedance(self.k2a)

    @property
    def columns(self):
        """The column images (WeightedColumns); geometry only, so kept in the static cache when there is one."""
        if self._columns is None:
            key = ("columns", self.k2a > 0)
            cache = self.static_cache if self.static_cache is not None else {}
            if key not in cache:
                cache[key] = self._make_columns(self.k2a > 0)
            self._columns = cache[key]
        return self._columns

    def _make_columns(self, dynamic):
        verts = self.mesh.verts
        if self.mesh.quarter:
            own = WeightedColumns(verts, self.mesh.aspect, self.basis, dynamic)
            return [own] + [own.of_image(s, meshmod.mirror(verts, s)) for s in range(1, 4)]
        if self.basis.quadrant is not None:         # the mirrored quadrant basis (Basis.mirrored)
            quadrant = WeightedColumns(verts[:len(verts) // 4], self.mesh.aspect, self.basis.quadrant, dynamic)
            return [WeightedColumns.whole(quadrant, verts)]
        return [WeightedColumns(verts, self.mesh.aspect, self.basis, dynamic)]

    def _rows(self, rows, out):
        """H for collocation points rows (P,) against every unknown into out (P, 2, n, 2) (row point, α,
        column, β): −(static rows + Σ_s sign_s · dynamic image s), the images added in one compiled pass each."""
        x = self.points[rows]
        np.negative(self._static_rows(rows, x).transpose(0, 2, 1, 3), out=out)
        if self.k2a > 0:
            for s, cols in enumerate(self.columns):
                compiled.subtract_image(out, self._dynamic(rows, x, cols, s), cols.scale, *self._sign(s))

    def _static(self, x, cols, s):
        """(1/w) f.p.∫ F_static w L_j over the functions of image s for the points x: (P, n, 2, 2), real."""
        A0, B0 = kernels.static_coefficients(self.nu)
        f = self._by_rules(x, cols.rules["static"], cols,
                           lambda *a: compiled.static_rule_sums(*a[:5], A0, B0, a[5]), float)
        p, e = self._near(x, cols, self.near_factor)
        if len(p):
            ray = rays.Rays(cols.edges, x[p], e, NEAR_T, 1)
            lines = None if self.m == 1 else self.basis.lines(ray.x, ray.e, e, s)
            f[p, e] = rays.static_finite_part(ray, self.mesh.aspect, A0, B0, lines)
        return self._finish(f, cols)

    def _dynamic(self, rows, x, cols, s):
        """∫ ΔF w L_j over every column function for the points x (rows): (P, E, M, 3) (F11, F12, F22), complex,
        not yet scaled by 1/w (compiled.subtract_image does)."""
        table = self._table()
        f = self._by_rules(x, cols.rules["dynamic"], cols,
                           lambda *a: compiled.dynamic_rule_sums(*a[:5], table.k2, kernels.TABLE_STEP, table.table, a[5]),
                           complex)
        p, e, geo = self._near_rays(rows, x, cols, s)
        if len(p):
            f[p, e] = rays.dynamic_integral(geo, table)
        return f

    def _near_rays(self, rows, x, cols, s):
        """The pairs (p, e) within DYNAMIC_NEAR diameters and their rays.DynamicRays (geometry: kept in the
        static cache, when there is one, for the other harmonics)."""
        key = ("dynamic rays", int(rows[0]), int(rows[-1]) + 1, s)
        if self.static_cache is not None and key in self.static_cache:
            return self.static_cache[key]
        p, e = self._near(x, cols, DYNAMIC_NEAR)
        geo = None
        if len(p):
            ray = rays.Rays(cols.edges, x[p], e, DYNAMIC_T, DYNAMIC_U)
            geo = rays.DynamicRays(ray, self.mesh.aspect, None if self.m == 1 else self.basis.lines(ray.x, ray.e, e, s))
        if self.static_cache is not None:
            self.static_cache[key] = (p, e, geo)
        return p, e, geo

    def _by_rules(self, x, rules, cols, sums, dtype):
        """The coarse element rule for every pair, the fine one within MID_FACTOR diameters: (P, E, M, 3);
        sums(x, pair_p, pair_e, pts, wts, out) is a loop of bem.compiled."""
        fine, coarse = rules
        f = np.empty((len(x), coarse[0].shape[0], coarse[1].shape[2], 3), dtype=dtype)
        p, e = np.indices(f.shape[:2]).reshape(2, -1)
        sums(x, p, e, *coarse, f)
        if fine is not None:
            sums(x, *self._near(x, cols, MID_FACTOR), *fine, f)
        return f

    def _finish(self, f, cols):
        f = f * cols.scale[None, :, :, None]
        return _tensor22(f.reshape(f.shape[0], -1, 3))

    def _near(self, x, cols, factor):
        """(point, element) pairs closer than factor × the element's diameter (its own element always)."""
        dist = np.linalg.norm(cols.centroids[None, :, :] - x[:, None, :], axis=2)
        return np.nonzero(dist < max(factor, 0.5) * cols.diam[None, :])

    def load(self, tau=1.0):
        """Uniform face traction τ along x1 at every collocation point: (2n,)."""
        rhs = np.zeros((self.n, 2), dtype=complex)
        rhs[:, 0] = tau
        return rhs.reshape(-1)


def _fit_moments(pts, wts, ref_pts, ref_w, centre, diam, degree):
    """Weights (E, Q, M) corrected by least norm so that the rule integrates every monomial of degree ≤
    `degree` (times w·L_j) as the reference rule does: W + Vᵀ(VVᵀ)⁻¹(m − VW), V the monomials at the nodes
    (degree None: unchanged)."""
    if degree is None:
        return wts
    exps = [(a, k - a) for k in range(degree + 1) for a in range(k + 1)]

    def mono(y):
        z = (y - centre[:, None, :]) / diam[:, None, None]
        return np.stack([z[..., 0] ** a * z[..., 1] ** b for a, b in exps], axis=1)    # (E, nα, Q)
    V = mono(pts)
    m = np.einsum("eaq,eqj->eaj", mono(ref_pts), ref_w)
    gram = np.einsum("eaq,ebq->eab", V, V)
    lam = np.linalg.solve(gram, m - np.einsum("eaq,eqj->eaj", V, wts))
    return wts + np.einsum("eaq,eaj->eqj", V, lam)


def _compress(pts, wts):
    """The element rule without the nodes of padding edges (zero weight): valid nodes first, cut at the most."""
    order = np.argsort(wts == 0, axis=1, kind="stable")
    keep = int((wts != 0).sum(axis=1).max())
    take = order[:, :keep]
    return np.take_along_axis(pts, take[..., None], axis=1), np.take_along_axis(wts, take, axis=1)


def _tensor22(f):
    """(…, 3) stacked (F11, F12, F22) → (…, 2, 2)."""
    out = np.empty(f.shape[:-1] + (2, 2), dtype=f.dtype)
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = f[..., 0], f[..., 1], f[..., 1], f[..., 2]
    return out
