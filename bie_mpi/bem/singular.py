"""Singular and near-singular integrals over flat polygonal elements.

Elements are ``verts`` (E, V, 2), counter-clockwise, padded to V vertices by repeating the last one;
zero-length edges are ignored.  Edge e: P1 -> P2, length L, unit tangent t, outward normal
n = (t2, -t1); for a point x, r = y - x = d n + s t with d = (P1 - x).n, s in [s1, s1 + L], rho^2 = d^2 + s^2.

Static finite parts (Hadamard, circular exclusion when x is inside; ordinary integrals outside):

    S    = f.p. int r^-3 dA          = -oint dth / R(th)           = -sum_e d int_e ds / rho^3
    M_ab = f.p. int r_a r_b r^-5 dA  = -oint u_a u_b / R(th) dth   = -sum_e d int_e r_a r_b / rho^5 ds

(polar coordinates about x: f.p. int_0^R r^-2 dr = -1/R, and dth = d ds / rho^2 along an edge).
The same follows from div(r/r^3) = -r^-3 and div(r r_a r_b/r^5) = -r_a r_b/r^5, the circle |r| = eps
giving the dropped 2 pi/eps and pi delta_ab/eps.  With g = s/rho (g_i at s_i):

    d int ds/rho^3       = [g]/d =: A,                      S contribution  -A
    d^3 int ds/rho^5     = A (w1 + w2 + w12)/3 =: Cnn,       w_i = d^2/rho_i^2,  w12 = 1 - g1 g2
    d^2 int s ds/rho^5   = -(d^2/3)[rho^-3] =: Cnt,          M contribution  -(Cnn nn + Cnt (nt + tn) + Ctt tt)
    d   int s^2 ds/rho^5 = A (g1^2 + g1 g2 + g2^2)/3 =: Ctt, (Cnn + Ctt = A, so M11 + M22 = S).

No threshold is used for x on (or near) an edge's line outside the edge: when s1 s2 > 0 the
differences are rewritten without cancellation, A = d L (s1 + s2)/(rho1 rho2 (s2 rho1 + s1 rho2)),
w12 = d^2 (s1^2 + s2^2 + d^2)/(rho1 rho2 (rho1 rho2 + s1 s2)), [rho^-3] = -L (s1 + s2)(rho1^2 + rho1 rho2
+ rho2^2)/((rho1 + rho2)(rho1 rho2)^3), so the O(d) contribution is exact to rounding, and 0 at d = 0
(the naive [g]/d loses everything at d = 1e-9).  For s1 s2 <= 0 the direct forms do not cancel, |d| > 0.

Seed paper App. B (r = x - y, n outward): J_3^{0,0}, J_5^{1,1}, J_5^{2,0}, J_5^{0,2} all hold as printed (tested);
each is (6M - M)/5 from M_ab = (delta_ab S + oint R_a n_b/r^3)/3 and M_ab = oint R_a R_b (R.n)/r^5, R = x - y.
"""
import numpy as np

__all__ = ["static_integrals", "fan_rule", "polar_rule", "polygon_area_centroid", "triangle_rule"]

#: An edge is ignored when its length is <= EDGE_TOL times the element's longest edge.
EDGE_TOL = 1e-13


def _valid_edges(verts):
    """(E, V) mask: edge i (P_i -> P_{i+1}) longer than EDGE_TOL times the element's longest edge."""
    length = np.linalg.norm(np.roll(verts, -1, axis=1) - verts, axis=2)
    return length > EDGE_TOL * length.max(axis=1, keepdims=True)


def _edge(verts, i, valid):
    """Edge i of every element: P1 (E,2), unit tangent t (E,2), length L (E,); t = (1, 0), L = 0 if ignored."""
    p1 = verts[:, i]
    e = verts[:, (i + 1) % verts.shape[1]] - p1
    length = np.where(valid, np.hypot(e[:, 0], e[:, 1]), 0.0)
    t = np.where(valid[:, None], e / np.where(valid, length, 1.0)[:, None], [1.0, 0.0])
    return p1, t, length


def static_integrals(x, verts):
    """(S, M11, M12, M22), each (P, E): S = f.p. int r^-3 dA, M_ab = f.p. int r_a r_b r^-5 dA, r = y - x."""
    x = np.asarray(x, dtype=float)
    verts = np.asarray(verts, dtype=float)
    shape = (x.shape[0], verts.shape[0])
    S, M11, M12, M22 = (np.zeros(shape) for _ in range(4))
    valid_all = _valid_edges(verts)
    for i in range(verts.shape[1]):
        valid = valid_all[:, i]
        p1, t, length = _edge(verts, i, valid)
        n0, n1, t0, t1 = t[:, 1], -t[:, 0], t[:, 0], t[:, 1]
        dx = p1[None, :, 0] - x[:, 0, None]
        dy = p1[None, :, 1] - x[:, 1, None]
        d = dx * n0 + dy * n1
        s1 = dx * t0 + dy * t1
        s2 = s1 + length
        rho1, rho2 = np.hypot(d, s1), np.hypot(d, s2)
        same = s1 * s2 > 0.0  # x projects outside the edge: cancellation-free forms
        g1, g2 = s1 / rho1, s2 / rho2
        d2 = d * d
        sum_s = s1 + s2
        p12 = rho1 * rho2
        A = np.where(same,
                     d * length * sum_s / (p12 * np.where(same, s2 * rho1 + s1 * rho2, 1.0)),
                     (g2 - g1) / np.where(d == 0.0, 1.0, d))
        w12 = np.where(same, d2 * (s1 * s1 + s2 * s2 + d2) / (p12 * (p12 + s1 * s2)), 1.0 - g1 * g2)
        c_nn = A * (d2 / rho1**2 + d2 / rho2**2 + w12) / 3.0
        c_tt = A * (g1 * g1 + g1 * g2 + g2 * g2) / 3.0
        c_nt = d2 * length * sum_s * (rho1**2 + p12 + rho2**2) / (3.0 * (rho1 + rho2) * p12**3)
        keep = valid[None, :]
        S -= np.where(keep, A, 0.0)
        M11 -= np.where(keep, c_nn * n0 * n0 + 2.0 * c_nt * n0 * t0 + c_tt * t0 * t0, 0.0)
        M12 -= np.where(keep, c_nn * n0 * n1 + c_nt * (n0 * t1 + t0 * n1) + c_tt * t0 * t1, 0.0)
        M22 -= np.where(keep, c_nn * n1 * n1 + 2.0 * c_nt * n1 * t1 + c_tt * t1 * t1, 0.0)
    return S, M11, M12, M22


def polygon_area_centroid(verts):
    """Shoelace: area = (1/2) sum c_i, centroid = P0 + sum (q_i + q_{i+1}) c_i / (6 area),
    q_i = P_i - P0, c_i = q_i x q_{i+1} (padded edges give c_i = 0)."""
    verts = np.asarray(verts, dtype=float)
    q = verts - verts[:, :1]
    qn = np.roll(q, -1, axis=1)
    c = q[..., 0] * qn[..., 1] - q[..., 1] * qn[..., 0]
    area = 0.5 * c.sum(axis=1)
    centroid = verts[:, 0] + ((q + qn) * c[..., None]).sum(axis=1) / (6.0 * area[:, None])
    return area, centroid


def triangle_rule(degree, subdivide=1):
    """Symmetric rule on a triangle: barycentric points (Q, 3), weights (Q,) summing to 1.
    degree 1: centroid; 2: (2/3, 1/6, 1/6), w = 1/3; 5: 7-point Radau (Strang-Fix), w0 = 9/40,
    b = (6 -+ sqrt15)/21, a = 1 - 2b, w = (155 -+ sqrt15)/1200.  subdivide=m: m^2 similar sub-triangles."""
    if degree == 1:
        bary, w = np.full((1, 3), 1.0 / 3.0), np.ones(1)
    elif degree == 2:
        bary = np.full((3, 3), 1.0 / 6.0) + 0.5 * np.eye(3)
        w = np.full(3, 1.0 / 3.0)
    elif degree == 5:
        r15 = np.sqrt(15.0)
        rows, w = [np.full(3, 1.0 / 3.0)], [9.0 / 40.0]
        for b, wb in (((6.0 - r15) / 21.0, (155.0 - r15) / 1200.0), ((6.0 + r15) / 21.0, (155.0 + r15) / 1200.0)):
            for k in range(3):
                row = np.full(3, b)
                row[k] = 1.0 - 2.0 * b
                rows.append(row)
                w.append(wb)
        bary, w = np.array(rows), np.array(w)
    else:
        raise ValueError(f"degree must be 1, 2 or 5, not {degree}")
    m = int(subdivide)
    if m == 1:
        return bary, w
    # Sub-triangles in (lam1, lam2) lattice coordinates: "up" (i,j),(i+1,j),(i,j+1); "down" (i+1,j+1),(i,j+1),(i+1,j).
    corners = []
    for i in range(m):
        for j in range(m - i):
            corners.append(((i, j), (i + 1, j), (i, j + 1)))
            if i + j < m - 1:
                corners.append(((i + 1, j + 1), (i, j + 1), (i + 1, j)))
    c = np.array(corners, dtype=float) / m  # (m^2, 3 corners, 2) in (lam1, lam2)
    c3 = np.concatenate([1.0 - c.sum(axis=2, keepdims=True), c], axis=2)  # (m^2, 3, 3) barycentric
    sub = np.einsum("qk,tkj->tqj", bary, c3).reshape(-1, 3)
    return sub, np.tile(w, len(corners)) / m**2


def fan_rule(verts, degree, subdivide=1):
    """Fan quadrature: triangles (C, P_i, P_{i+1}), C the vertex centroid (distinct vertices),
    weight = signed triangle area x rule weight.  Returns pts (E, Q, 2), w (E, Q), Q = V x rule size."""
    verts = np.asarray(verts, dtype=float)
    E, V, _ = verts.shape
    valid = _valid_edges(verts)  # edge i valid <=> P_i counted once
    centre = (verts * valid[..., None]).sum(axis=1) / valid.sum(axis=1)[:, None]
    a = verts - centre[:, None]
    b = np.roll(verts, -1, axis=1) - centre[:, None]
    area = 0.5 * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) * valid  # (E, V)
    bary, w = triangle_rule(degree, subdivide)
    pts = (centre[:, None, None] + bary[None, None, :, 1, None] * a[:, :, None]
           + bary[None, None, :, 2, None] * b[:, :, None])
    return pts.reshape(E, -1, 2), (area[..., None] * w).reshape(E, -1)


def polar_rule(x, verts, n_theta, n_r):
    """Rule for int_Omega f dA, f ~ 1/r at x (E, 2) inside element e: triangles (x, P_i, P_{i+1}),
    y = x + r u(th), th in [0, dphi_i] (Gauss-Legendre), r = R(th) tau, tau in [0, 1] (Gauss-Legendre),
    R(th) = ((P_i - x) x e)/(u x e), weight = w_th dphi/2 * w_tau R/2 * r.  Returns (E, Q, 2), (E, Q)."""
    x = np.asarray(x, dtype=float)
    verts = np.asarray(verts, dtype=float)
    E, V, _ = verts.shape
    gt, wt = np.polynomial.legendre.leggauss(n_theta)
    gr, wr = np.polynomial.legendre.leggauss(n_r)
    tau, wtau = 0.5 * (gr + 1.0), 0.5 * wr
    pts = np.empty((E, V, n_theta, n_r, 2))
    wts = np.empty((E, V, n_theta, n_r))
    valid_all = _valid_edges(verts)
    for i in range(V):
        valid = valid_all[:, i]
        p1, t, _ = _edge(verts, i, valid)
        a = p1 - x
        b = verts[:, (i + 1) % V] - x
        dphi = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)) * valid
        th = np.arctan2(a[:, 1], a[:, 0])[:, None] + 0.5 * (gt + 1.0) * dphi[:, None]  # (E, n_theta)
        u = np.stack([np.cos(th), np.sin(th)], axis=-1)
        num = (a[:, 0] * t[:, 1] - a[:, 1] * t[:, 0])[:, None]
        den = u[..., 0] * t[:, None, 1] - u[..., 1] * t[:, None, 0]
        R = np.where(valid[:, None], num / np.where(valid[:, None], den, 1.0), 0.0)
        r = R[..., None] * tau  # (E, n_theta, n_r)
        pts[:, i] = np.where(valid[:, None, None, None], x[:, None, None] + r[..., None] * u[:, :, None],
                             p1[:, None, None])  # ignored edges: zero weight at the vertex, not at x
        wts[:, i] = (0.5 * dphi[:, None] * wt)[..., None] * R[..., None] * wtau * r
    return pts.reshape(E, -1, 2), wts.reshape(E, -1)
