"""Polynomial φ per element for the √-weighted families: Δu = w·φ, φ of degree 0 or 2 on each element.

Degree d has M = (d+1)(d+2)/2 nodal functions per element, collocated at M interior points; the
unknowns are Δu at those points, so the solver reads them as for piecewise constants. Points and
basis live in the element's frame: centre c (polygon centroid), principal axes of its area and
their spreads s1, s2 (√ of the eigenvalues of the second area moment):
    degree 0: c;
    degree 2: c and five points c + ρ (s1 cos θ_j e1 + s2 sin θ_j e2), θ_j = π/2 + 2πj/5, ρ = POINT_RADIUS
              (six points, five on an ellipse and one inside it: unisolvent for quadratics).
L_j(y) = Σ_m C[j, m] ξ^a η^b, (ξ, η) the frame coordinates of y in units of s1, s2, (a, b) the
monomials of degree ≤ d; C inverts the Vandermonde matrix of the points. Images of a quadrant
element use the mirrored basis: L_j(M_s y).
"""
import numpy as np

from . import mesh as meshmod, rays

# Radius (in units of the element's spreads) of the outer collocation points of degree 2; 1.2 puts
# them at about 0.7 of the way to the edge of a square element.
POINT_RADIUS = 1.2
DEGREES = (0, 2)
# mesh.element of the √-weighted families → degree of φ.
FAMILY_DEGREE = {"sqrt_constant": 0, "sqrt_quadratic": 2}


def points_per_element(element):
    """Unknown points per element of mesh.element (1 for piecewise constants)."""
    degree = FAMILY_DEGREE.get(element)
    return 1 if degree is None else len(monomials(degree))


def case_basis(case, mesh):
    """The basis of the case's family on its mesh (bem.mesh.build(case)), None for piecewise constants; on
    the whole crack the mirrored quadrant basis (Basis.mirrored)."""
    degree = FAMILY_DEGREE.get(case["mesh"]["element"])
    if degree is None:
        return None
    if mesh.quarter:
        return Basis(mesh, degree)
    return Basis.mirrored(Basis(meshmod.build({**case, "solver": {**case["solver"], "symmetry": "quarter"}}), degree))


def monomials(degree):
    """Exponents (a, b) of ξ^a η^b with a + b ≤ degree."""
    return [(a, k - a) for k in range(degree + 1) for a in range(k, -1, -1)]


class Basis:
    """Nodal basis of degree 0 or 2 on the elements of a quadrant (or full) mesh.

    points (N, M, 2): collocation points; frame: centre (N, 2), axes (N, 2, 2) (rows e1, e2), spread
    (N, 2); coef (N, M, M): C[e, j, m]."""

    def __init__(self, mesh, degree):
        if degree not in DEGREES:
            raise ValueError(f"basis degree must be one of {DEGREES}, not {degree!r}")
        self.degree = degree
        self.exps = monomials(degree)
        self.m = len(self.exps)
        self.centre = mesh.centroids
        self.axes, self.spread = _frames(mesh.verts, mesh.centroids)
        if degree == 0:
            local = np.zeros((1, 2))
        else:
            th = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
            local = np.concatenate([[[0.0, 0.0]], POINT_RADIUS * np.stack([np.cos(th), np.sin(th)], 1)])
        self.points = self.centre[:, None, :] + np.einsum("mk,ek,ekd->emd", local, self.spread, self.axes)
        V = self._monomials(self.points)                     # (N, M points, M monomials)
        self.coef = np.linalg.inv(V).transpose(0, 2, 1)      # L_j = Σ_m C[j, m] mono_m
        self.quadrant = None                                 # Basis.mirrored: the quadrant's basis

    def _monomials(self, y, elem=None):
        """ξ^a η^b at points y (E, ..., 2) of elements elem (E,) (all elements when None): (E, ..., M)."""
        idx = slice(None) if elem is None else elem
        c, ax, sp = self.centre[idx], self.axes[idx], self.spread[idx]
        shape = (len(c),) + (1,) * (y.ndim - 2)
        rel = y - c.reshape(shape + (2,))
        xi = np.sum(rel * ax[:, 0].reshape(shape + (2,)), axis=-1) / sp[:, 0].reshape(shape)
        eta = np.sum(rel * ax[:, 1].reshape(shape + (2,)), axis=-1) / sp[:, 1].reshape(shape)
        return np.stack([xi ** a * eta ** b for a, b in self.exps], axis=-1)

    @classmethod
    def mirrored(cls, quarter):
        """The basis of the whole crack (bem.mesh.full_from_quarter) whose image elements carry the mirrored
        quadrant basis, so that a full-crack solve is the quarter solve's exact mirror image."""
        full = cls.__new__(cls)
        full.degree, full.exps, full.m = quarter.degree, quarter.exps, quarter.m
        mirrors = np.array(meshmod.MIRRORS)[:, None, :]                  # (4 images, 1, 2)
        full.centre = (quarter.centre[None] * mirrors).reshape(-1, 2)
        full.points = (quarter.points[None] * mirrors[:, :, None, :]).reshape(-1, quarter.m, 2)
        full.axes = (quarter.axes[None] * mirrors[:, :, None, :]).reshape(-1, 2, 2)
        full.spread = np.tile(quarter.spread, (4, 1))
        full.coef = np.tile(quarter.coef, (4, 1, 1))
        full.quadrant = quarter
        return full

    def point_areas(self, edges):
        """∫_e L_j dA (N, M), exact on the curved elements (bem.rays.Edges): the area each unknown point
        stands for in sums over the crack (energy); they add up to the element areas."""
        pts, wts = rays.element_rule(edges, self.centre, 6, 6, weighted=False)
        return np.einsum("eq,eqj->ej", wts, self.values(pts, np.arange(len(self.centre))))

    def lines(self, x, e, elem, image=0):
        """The frame coordinates along rays x + r ê, linear in r: ξ = ξ0 + r ξ1, η = η0 + r η1, for points
        x (K, 2), directions ê (K, ..., 2) and elements elem (K,) of image `image`. Returns (x0 (K, 2),
        x1 (K, ..., 2), coef (K, M, M), exps (M, 2)): with them L_j(x + rê) = Σ_m coef[j, m] ξ^a η^b is a
        polynomial of degree ≤ 2 in r (bem.compiled.ray_sums)."""
        mirror = np.array(meshmod.MIRRORS[image])
        centre, ax, sp = self.centre[elem], self.axes[elem], self.spread[elem]
        a = ax / sp[..., None]                                                  # (K, 2 frame axes, 2)
        x0 = np.einsum("kd,kfd->kf", x * mirror - centre, a)
        ek = (e * mirror).reshape(len(elem), -1, 2)
        x1 = np.matmul(ek, a.transpose(0, 2, 1)).reshape(e.shape)
        return x0, np.ascontiguousarray(x1), np.ascontiguousarray(self.coef[elem]), np.array(self.exps, dtype=np.int64)

    def values(self, y, elem, image=0):
        """L_j at points y (K, ..., 2) of image `image` of elements elem (K,): (K, ..., M)."""
        yq = y * np.array(meshmod.MIRRORS[image])
        mono = self._monomials(yq, elem)
        return np.einsum("k...m,kjm->k...j", mono, self.coef[elem])


def _frames(verts, centroids):
    """Principal axes (N, 2, 2) and spreads (N, 2) of each polygon's area (shoelace second moments)."""
    p = verts - centroids[:, None, :]
    q = np.roll(p, -1, axis=1)
    c = p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]
    area = 0.5 * c.sum(axis=1)
    ixx = np.sum(c * (p[..., 0] ** 2 + p[..., 0] * q[..., 0] + q[..., 0] ** 2), axis=1) / 12.0
    iyy = np.sum(c * (p[..., 1] ** 2 + p[..., 1] * q[..., 1] + q[..., 1] ** 2), axis=1) / 12.0
    ixy = np.sum(c * (2 * p[..., 0] * p[..., 1] + p[..., 0] * q[..., 1] + q[..., 0] * p[..., 1]
                      + 2 * q[..., 0] * q[..., 1]), axis=1) / 24.0
    moment = np.stack([np.stack([ixx, ixy], -1), np.stack([ixy, iyy], -1)], -2) / area[:, None, None]
    lam, vec = np.linalg.eigh(moment)
    return vec.transpose(0, 2, 1), np.sqrt(lam)
