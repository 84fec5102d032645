"""Quadrature along rays for the √-weighted density Δu = w·φ, w(y) = √(1 − y1²/a² − y2²/b²) (a = 1).

Elements are the mesh polygons with every edge whose two ends lie on the front replaced by the
front arc between them, so the elements tile the ellipse exactly. Integrals over element e seen
from a point x are taken in polar coordinates about x, edge by edge (boundary CCW, P(t), t ∈ [0, 1]):

    ∫_e f dA = Σ_edges ∫_0^1 dt θ'(t) ∫_0^{R(t)} f(x + r ê) r dr,    θ' = ((P − x) × P')/R²,

valid for x inside or outside e (outside, the signed triangles cancel where e is not). For the
static kernel F = g(ê)/r³ with density w this is hypersingular at r = 0; its Hadamard finite part
(circular exclusion) is, per ray, with f(r) = w(x + r ê), f0 = w(x), f1 = ∇w(x)·ê:

    f.p.∫_0^R f/r² dr = (1/R) ∫_0^1 (f(Ru) − f0 − f1 R u)/u² du − f0/R + f1 ln R,

(the ln ε terms cancel over the circle because g(ê) is even and f1 odd in ê). The dynamic
remainder ΔF = O(1/r) needs no finite part. Near the front w ~ √distance: u = v(2 − v) on every
ray (√(1 − u) = 1 − v) and t = s²-type grading at edge ends on the front make the integrands
smooth in the Gauss variables.
"""
import numpy as np

from .kernels import TABLE_STEP

# An edge end is on the front when |1 − ρ²| is below this (the mesh puts front vertices on it to rounding).
ON_FRONT = 1e-9


def weight(y, aspect):
    """w(y) = √(1 − y1² − y2²/b²), 0 outside (y (..., 2), b = aspect)."""
    return np.sqrt(np.maximum(0.0, 1.0 - y[..., 0] ** 2 - (y[..., 1] / aspect) ** 2))


def gauss01(n):
    """Gauss–Legendre nodes and weights on [0, 1]."""
    g, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (g + 1.0), 0.5 * w


class Edges:
    """The edges of elements (E, V, 2): straight, or front arcs; evaluated at parameters t.

    arc (E, V): edge i joins two front points; beta0, dbeta (E, V): its parametric angles;
    front0, front1 (E, V): the edge's start / end lies on the front (grading of t)."""

    def __init__(self, verts, aspect):
        self.verts, self.aspect = np.asarray(verts, float), float(aspect)
        self.nxt = np.roll(self.verts, -1, axis=1)
        rho2 = self.verts[..., 0] ** 2 + (self.verts[..., 1] / aspect) ** 2
        on = np.abs(rho2 - 1.0) < ON_FRONT
        self.length = np.linalg.norm(self.nxt - self.verts, axis=2)
        self.valid = self.length > 1e-13 * self.length.max(axis=1, keepdims=True)
        self.front0, self.front1 = on & self.valid, np.roll(on, -1, axis=1) & self.valid
        self.arc = self.front0 & self.front1
        b0 = np.arctan2(self.verts[..., 1] / aspect, self.verts[..., 0])
        b1 = np.arctan2(self.nxt[..., 1] / aspect, self.nxt[..., 0])
        self.beta0 = b0
        self.dbeta = np.mod(b1 - b0 + np.pi, 2 * np.pi) - np.pi

    def grade(self, s):
        """t(s) and dt/ds (E, V, n) at Gauss nodes s (n,) in [0, 1]: s² toward straight edge ends on the
        front, smoothstep s²(3 − 2s) when both ends are (arcs are not graded)."""
        f0 = (self.front0 & ~self.arc)[..., None]
        f1 = (self.front1 & ~self.arc)[..., None]
        t = np.where(f0 & f1, s * s * (3 - 2 * s), np.where(f0, s * s, np.where(f1, 1 - (1 - s) ** 2, s)))
        dt = np.where(f0 & f1, 6 * s * (1 - s), np.where(f0, 2 * s, np.where(f1, 2 * (1 - s), 1.0 + 0 * s)))
        return t, dt

    def points(self, t, elem=slice(None)):
        """P(t), P'(t) (K, V, n, 2) at t (K, V, n) on the edges of elements elem (K,) (all by default)."""
        p0, p1 = self.verts[elem], self.nxt[elem]
        line = p0[:, :, None] + t[..., None] * (p1 - p0)[:, :, None]
        dline = np.broadcast_to((p1 - p0)[:, :, None], line.shape)
        beta = self.beta0[elem][..., None] + t * self.dbeta[elem][..., None]
        db = self.dbeta[elem][..., None]
        arc = np.stack([np.cos(beta), self.aspect * np.sin(beta)], axis=-1)
        darc = np.stack([-np.sin(beta), self.aspect * np.cos(beta)], axis=-1) * db[..., None]
        is_arc = self.arc[elem][..., None, None]
        return np.where(is_arc, arc, line), np.where(is_arc, darc, dline)

    def area_centroid(self, n=16):
        """Exact areas and centroids of the curved elements: ½∮ x × dx and ⅓∮ x (x × dx)."""
        s, ws = gauss01(n)
        t, dt = self.grade(s)
        p, dp = self.points(t)
        cross = (p[..., 0] * dp[..., 1] - p[..., 1] * dp[..., 0]) * (ws * dt) * self.valid[..., None]
        area = 0.5 * cross.sum(axis=(1, 2))
        centroid = (p * cross[..., None]).sum(axis=(1, 2)) / (3.0 * area[:, None])
        return area, centroid


def _cluster(edges, x, elem, s, t, dt):
    """Sinh clustering of the t nodes on edges that are not graded (interior edges, arcs) around the foot
    t0 of x on the edge's chord (clamped to it), at the scale δ = |x − chord(t0)| / chord length:
    t = t0 + δ sinh(μ0 + (μ1 − μ0) s), μ0 = asinh(−t0/δ), μ1 = asinh((1 − t0)/δ)  (Johnston & Elliott
    2005: the nearly singular peak of width δ is spread over the whole rule). Graded edges keep (t, dt)."""
    p0, p1 = edges.verts[elem], edges.nxt[elem]
    chord = p1 - p0
    L2 = np.maximum(np.sum(chord * chord, axis=-1), 1e-300)
    rel = x[:, None, :] - p0
    t0 = np.clip(np.sum(rel * chord, axis=-1) / L2, 0.0, 1.0)
    foot = rel - t0[..., None] * chord
    delta = np.maximum(np.sqrt(np.sum(foot * foot, axis=-1) / L2), 1e-8)
    mu0, mu1 = np.arcsinh(-t0 / delta), np.arcsinh((1.0 - t0) / delta)
    mu = mu0[..., None] + (mu1 - mu0)[..., None] * s
    ts = t0[..., None] + delta[..., None] * np.sinh(mu)
    dts = delta[..., None] * np.cosh(mu) * (mu1 - mu0)[..., None]
    plain = ~((edges.front0 | edges.front1) & ~edges.arc)[elem][..., None]
    return np.where(plain, ts, t), np.where(plain, dts, dt)


class Rays:
    """Rays from points x (P, 2) to the boundary nodes of elements (P paired with E): geometry only.

    For pair k (point x_k, element e_k): nodes y (K, V, nt, nu, 2), the ray length R (K, V, nt), unit
    ê (K, V, nt, 2) and the angular weight W_t = w_s·t'(s)·θ'(t) (K, V, nt); u, w_u the radial nodes
    (after u = v(2 − v)). cluster: t nodes clustered toward x (_cluster), for nearly singular pairs."""

    def __init__(self, edges, x, elem, nt, nu, cluster=True):
        s, ws = gauss01(nt)
        t, dt = edges.grade(s)
        t, dt = t[elem], dt[elem]
        if cluster:
            t, dt = _cluster(edges, x, elem, s, t, dt)
        p, dp = edges.points(t, elem)
        rel = p - x[:, None, None, :]
        R2 = np.sum(rel * rel, axis=-1)
        ok = edges.valid[elem][..., None] & (R2 > 0)
        self.R = np.sqrt(np.where(ok, R2, 1.0))
        self.e = rel / self.R[..., None]
        theta_t = (rel[..., 0] * dp[..., 1] - rel[..., 1] * dp[..., 0]) / self.R ** 2
        self.Wt = np.where(ok, ws * dt * theta_t, 0.0)
        self.on_front = np.broadcast_to(edges.arc[elem][..., None], self.R.shape)
        v, wv = gauss01(nu)
        self.u, self.wu = v * (2 - v), wv * 2 * (1 - v)
        self.x = x
        self.y = x[:, None, None, None, :] + (self.R[..., None] * self.u)[..., None] * self.e[..., None, :]


def _tensor(e, c0, c1):
    """(F11, F12, F22)-stacked c0 δ + c1 ê ê  (…, 3) for ê (…, 2) and scalars c0, c1 (…)."""
    return np.stack([c0 + c1 * e[..., 0] ** 2, c1 * e[..., 0] * e[..., 1], c0 + c1 * e[..., 1] ** 2], axis=-1)


def radial_moments(w0, qe, se, R, on_front=False):
    """(J0, J1, J2) = (f.p.∫_0^R w/r² dr, f.p.∫_0^R w/r dr, ∫_0^R w dr) in closed form along a ray, with
    w² = α + βu + γu² exactly (u = r/R; α = w0², β = −2R·qe, γ = −R²·se, qe = x1ê1 + x2ê2/b²,
    se = ê1² + ê2²/b²) and z = (2γu + β)/√Δ:

        ∫_0^1 (√Q − √α)/u du = √Q1 − √α − (β/(2√−γ))[asin z]_0^1 + √α ln(4α/(2α + β + 2√α√Q1)),
        ∫_0^1 √Q du = [(2γu + β)√Q/(4γ)]_0^1 − ((4αγ − β²)/(8γ√−γ)) [asin z]_0^1,

    (from ∫√Q/u² = −√Q/u + (β/2)∫du/(u√Q) + γ∫du/√Q and its kin); the finite parts add −w0/R + f1 ln R to
    the first (f1 = −qe/w0) and w0 ln R to the second; J2 = R × the third. on_front: rays ending on the
    front arc, where w = 0 exactly (α + β + γ would leave a rounding residue whose √ is ~1e-8)."""
    alpha, beta, gamma = w0 * w0, -2.0 * R * qe, -R * R * se
    q1 = np.where(on_front, 0.0, np.maximum(0.0, alpha + beta + gamma))   # w² at the ray's end
    ra, rq, rg = np.sqrt(alpha), np.sqrt(q1), np.sqrt(-gamma)
    root = np.sqrt(beta * beta - 4.0 * alpha * gamma)
    dasin = np.arcsin(np.clip((2.0 * gamma + beta) / root, -1.0, 1.0)) - np.arcsin(np.clip(beta / root, -1.0, 1.0))
    log4 = np.log(4.0 * alpha / (2.0 * alpha + beta + 2.0 * ra * rq))
    I0 = ra - rq + beta / (2.0 * ra) * (1.0 + log4) + rg * dasin
    I1 = rq - ra - beta / (2.0 * rg) * dasin + ra * log4
    I2 = ((2.0 * gamma + beta) * rq - beta * ra) / (4.0 * gamma) - (4.0 * alpha * gamma - beta * beta) / (8.0 * gamma * rg) * dasin
    return I0 / R - w0 / R - qe / w0 * np.log(R), I1 + w0 * np.log(R), R * I2


def _tensor_sum(rays, lines, iso, aniso):
    """Σ_{edges, t} W_t Σ_k P_k (iso_k δ + aniso_k ê ê)/(4π) as (K, M, 3) (F11, F12, F22), from the radial
    moments iso_k, aniso_k (K, V, nt) of r^k, with L(x + rê) = Σ_k P_k r^k from `lines`
    (bem.basis.Basis.lines; None: L = 1). rays: anything with the rays' Wt and e."""
    from . import compiled              # numba: loaded only by the runs that use the √-weighted families
    if lines is None:
        K = rays.Wt.shape[0]
        lines = (np.zeros((K, 2)), np.zeros(rays.e.shape), np.ones((K, 1, 1)), np.zeros((1, 2), dtype=np.int64))
    return compiled.ray_sums(rays.Wt, np.ascontiguousarray(rays.e), np.stack(iso), np.stack(aniso), *lines)


def static_finite_part(rays, aspect, A0, B0, lines=None):
    """f.p.∫_e F_static w L dA per pair (K, M, 3), F_static = (A0 δ + B0 ê ê)/(4π r³) (μ = 1), for the M
    functions L of the pair's element, quadratic at most, given along the rays by `lines`
    (bem.basis.Basis.lines; None: L = 1). Radial integrals in closed form (radial_moments), Gauss in t."""
    x, e = rays.x[:, None, None, :], rays.e
    w0 = weight(rays.x, aspect)[:, None, None]
    qe = x[..., 0] * e[..., 0] + x[..., 1] * e[..., 1] / aspect ** 2
    se = e[..., 0] ** 2 + (e[..., 1] / aspect) ** 2
    J = radial_moments(w0, qe, se, rays.R, rays.on_front)
    return _tensor_sum(rays, lines, [A0 * Jk for Jk in J], [B0 * Jk for Jk in J])


class DynamicRays:
    """What dynamic_integral needs of the rays, none of it frequency-dependent (kept across the
    harmonics of a mesh): the ray lengths R and radial nodes u (r = R u), base = w(y) w_u R / r² (K, V,
    nt, nu), the angular weights Wt, the directions e and the functions along the rays (`lines`)."""

    def __init__(self, rays, aspect, lines=None):
        self.R, self.u = rays.R, rays.u
        r = self.R[..., None] * self.u
        self.base = weight(rays.y, aspect) * rays.wu / (r * r) * rays.R[..., None]
        self.Wt, self.e, self.lines = rays.Wt, rays.e, lines


def dynamic_integral(geo, table):
    """∫_e ΔF w L dA per pair (K, M, 3), ΔF = (dA δ + dB ê ê)/(4π r³), (dA, dB) from `table`
    (kernels.CoefficientTable), with L as in static_finite_part (geo.lines): the radial moments
    ∫_0^R (dA, dB) w r^(k−2) dr, k = 0, 1, 2, by Gauss (compiled.dynamic_radial_moments), on the rays'
    geometry geo (DynamicRays)."""
    from . import compiled              # numba: see _tensor_sum
    iso, aniso = compiled.dynamic_radial_moments(geo.R, geo.u, geo.base, table.k2, TABLE_STEP, table.table)
    return _tensor_sum(geo, geo.lines, iso, aniso)


def element_rule(edges, centre, nt, nu, weighted=True):
    """A rule for ∫_e f w dA over every element (regular f): polar about `centre` (E, 2) inside it.
    Returns points (E, Q, 2) and weights (E, Q) that include w(y) (weighted=False: ∫_e f dA)."""
    rays = Rays(edges, centre, np.arange(len(centre)), nt, nu, cluster=False)
    r = rays.R[..., None] * rays.u
    wts = rays.Wt[..., None] * rays.wu * r * rays.R[..., None]
    if weighted:
        wts = wts * weight(rays.y, edges.aspect)
    E = len(centre)
    # Nodes of ignored (padding) edges carry no weight; put them on a vertex, away from any collocation point.
    pts = np.where((rays.Wt != 0)[..., None, None], rays.y, edges.verts[:, :1, None, None, :])
    return pts.reshape(E, -1, 2), wts.reshape(E, -1)
