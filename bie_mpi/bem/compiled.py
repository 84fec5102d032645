"""Compiled inner loops (numba) of the element rules of bem.weighted_operator: for each (point, element)
pair k = (p, e) of a list,

    out[p, e, j, c] = Σ_q F_c(y_eq − x_p) W[e, q, j],    (F_1, F_2, F_3) = (F11, F12, F22),

with F the static kernel (A0 δ + B0 r̂ r̂)/(4π r³) or the dynamic remainder (dA δ + dB r̂ r̂)/(4π r³),
(dA, dB)(k2 r) by the 4-point Lagrange interpolation of kernels.CoefficientTable. Per pair the kernel at
the nodes, then a short dot product per function: no (pairs × nodes) temporaries, about 25 flops per node plus 6 per node and function (static),
twice that in complex arithmetic (dynamic). Why compiled: NumPy ran these sums at ~0.16 Gflop/s
through its temporaries (docs/performance.md, "Assembly speed"). Compiled once per machine and cached
next to this file (numba cache=True).
"""
import numpy as np
from numba import njit
from numba.core import entrypoints

# numba runs every installed package's `numba_extensions` entry point before its first compile or cache
# load: a scan of all installed metadata, and here Debian's python3-sparse, which imports scipy.sparse
# (together ~0.1 s per process, measured with -X importtime). These loops use no extension: mark them loaded.
if hasattr(entrypoints, "_already_initialized"):
    entrypoints._already_initialized = True

INV_4PI = 1.0 / (4.0 * np.pi)


@njit(cache=True, nogil=True)
def _interpolate(table, sx):
    """(dA, dB) at sx = k2·r/step: 4-point Lagrange in `table` (n, 2), entry i at (i − 1)·step."""
    i = int(np.floor(sx))
    t = sx - i
    l0 = -t * (t - 1.0) * (t - 2.0) / 6.0
    l1 = (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0
    l2 = -(t + 1.0) * t * (t - 2.0) / 2.0
    l3 = (t + 1.0) * t * (t - 1.0) / 6.0
    dA = l0 * table[i, 0] + l1 * table[i + 1, 0] + l2 * table[i + 2, 0] + l3 * table[i + 3, 0]
    dB = l0 * table[i, 1] + l1 * table[i + 1, 1] + l2 * table[i + 2, 1] + l3 * table[i + 3, 1]
    return dA, dB


@njit(cache=True, nogil=True)
def table_coefficients(r, k2, step, table):
    """(dA, dB)(k2·r) for every r (flat, ≥ 0) by _interpolate (kernels.CoefficientTable)."""
    dA = np.empty(r.shape, dtype=np.complex128)
    dB = np.empty(r.shape, dtype=np.complex128)
    for n in range(r.shape[0]):
        dA[n], dB[n] = _interpolate(table, k2 * r[n] / step)
    return dA, dB


@njit(cache=True, nogil=True, fastmath=True)
def _contract(out, p, e, wts, f1, f2, f3):
    """out[p, e, j] = Σ_q (F11, F12, F22)[q] · wts[e, q, j] for every function j (the kernel at the nodes
    first, then one short dot product per function: vectorised, no stores per node)."""
    for j in range(wts.shape[2]):
        a1 = a2 = a3 = f1[0] * 0.0
        for q in range(f1.shape[0]):
            w = wts[e, q, j]
            a1 += f1[q] * w
            a2 += f2[q] * w
            a3 += f3[q] * w
        out[p, e, j, 0], out[p, e, j, 1], out[p, e, j, 2] = a1, a2, a3


@njit(cache=True, nogil=True, fastmath=True)
def static_rule_sums(x, pair_p, pair_e, pts, wts, A0, B0, out):
    """out[p, e] = Σ_q F_static(pts[e, q] − x[p]) ⊗ wts[e, q] for each pair (real)."""
    Q = pts.shape[1]
    f1, f2, f3 = np.empty(Q), np.empty(Q), np.empty(Q)
    for k in range(pair_p.shape[0]):
        p, e = pair_p[k], pair_e[k]
        x1, x2 = x[p, 0], x[p, 1]
        for q in range(Q):
            r1, r2 = pts[e, q, 0] - x1, pts[e, q, 1] - x2
            rr = r1 * r1 + r2 * r2
            s = INV_4PI / (rr * np.sqrt(rr))
            sb = s * B0 / rr
            f1[q], f2[q], f3[q] = s * A0 + sb * r1 * r1, sb * r1 * r2, s * A0 + sb * r2 * r2
        _contract(out, p, e, wts, f1, f2, f3)


@njit(cache=True, nogil=True, fastmath=True)
def dynamic_rule_sums(x, pair_p, pair_e, pts, wts, k2, step, table, out):
    """out[p, e] = Σ_q ΔF(pts[e, q] − x[p]) ⊗ wts[e, q] for each pair (complex); (dA, dB) from `table`
    (_interpolate)."""
    Q = pts.shape[1]
    f1, f2, f3 = np.empty(Q, np.complex128), np.empty(Q, np.complex128), np.empty(Q, np.complex128)
    for k in range(pair_p.shape[0]):
        p, e = pair_p[k], pair_e[k]
        x1, x2 = x[p, 0], x[p, 1]
        for q in range(Q):
            r1, r2 = pts[e, q, 0] - x1, pts[e, q, 1] - x2
            rr = r1 * r1 + r2 * r2
            r = np.sqrt(rr)
            dA, dB = _interpolate(table, k2 * r / step)
            s = INV_4PI / (rr * r)
            sa, sb = s * dA, s * dB / rr
            f1[q], f2[q], f3[q] = sa + sb * (r1 * r1), sb * (r1 * r2), sa + sb * (r2 * r2)
        _contract(out, p, e, wts, f1, f2, f3)


@njit(cache=True, nogil=True, fastmath=True)
def dynamic_radial_moments(R, u, base, k2, step, table):
    """The radial moments Σ_u (dA, dB)(k2 r) base r^m, m = 0, 1, 2, along every ray (r = R u): iso, aniso
    (3, K, V, nt) for bem.rays.dynamic_integral; R (K, V, nt), u (nu,), base (K, V, nt, nu)."""
    K, V, T = R.shape
    iso = np.zeros((3, K, V, T), dtype=np.complex128)
    aniso = np.zeros((3, K, V, T), dtype=np.complex128)
    for k in range(K):
        for v in range(V):
            for t in range(T):
                i0 = i1 = i2 = a0 = a1 = a2 = 0j
                for n in range(u.shape[0]):
                    r = R[k, v, t] * u[n]
                    dA, dB = _interpolate(table, k2 * r / step)
                    b = base[k, v, t, n]
                    dA, dB = dA * b, dB * b
                    i0 += dA
                    a0 += dB
                    i1 += dA * r
                    a1 += dB * r
                    i2 += dA * (r * r)
                    a2 += dB * (r * r)
                iso[0, k, v, t], iso[1, k, v, t], iso[2, k, v, t] = i0, i1, i2
                aniso[0, k, v, t], aniso[1, k, v, t], aniso[2, k, v, t] = a0, a1, a2
    return iso, aniso


@njit(cache=True, nogil=True)
def ray_sums(Wt, e, iso, aniso, x0, x1, coef, exps):
    """Σ_{edges, t} W_t Σ_k P_kj (iso_k δ + aniso_k ê ê) / (4π) per pair and function: (K, M, 3).

    Wt (K, V, nt) angular weights, e (K, V, nt, 2) ray directions, iso/aniso (3, K, V, nt) the radial
    moments of r^k (bem.rays); the functions along each ray, L_j(x + rê) = Σ_k P_kj r^k, from the frame
    coordinates ξ = ξ0 + r ξ1, η = η0 + r η1 (x0 (K, 2), x1 (K, V, nt, 2); bem.basis.Basis.lines):
    P_kj = Σ_m coef[j, m] [r^k] ξ^a η^b for the monomials (a, b) = exps[m], a + b ≤ 2. The sums over
    the rays are taken per monomial and mapped to the functions once per pair."""
    K, V, T = Wt.shape
    M = coef.shape[1]
    out = np.zeros((K, M, 3), dtype=iso.dtype)
    acc = np.zeros((M, 4), dtype=iso.dtype)          # per monomial: Σ w·iso, Σ w·aniso·(e1², e1e2, e2²)
    for k in range(K):
        acc[:] = 0.0
        for v in range(V):
            for t in range(T):
                w = Wt[k, v, t]
                if w == 0.0:
                    continue
                e1, e2 = e[k, v, t, 0], e[k, v, t, 1]
                for m in range(M):
                    c0, c1, c2 = 1.0, 0.0, 0.0
                    na = exps[m, 0]
                    for f in range(exps[m, 0] + exps[m, 1]):     # × (u0 + u1 r), one linear factor at a time
                        d = 0 if f < na else 1
                        u0, u1 = x0[k, d], x1[k, v, t, d]
                        c2 = c2 * u0 + c1 * u1
                        c1 = c1 * u0 + c0 * u1
                        c0 = c0 * u0
                    si = w * (c0 * iso[0, k, v, t] + c1 * iso[1, k, v, t] + c2 * iso[2, k, v, t])
                    sa = w * (c0 * aniso[0, k, v, t] + c1 * aniso[1, k, v, t] + c2 * aniso[2, k, v, t])
                    acc[m, 0] += si
                    acc[m, 1] += sa * (e1 * e1)
                    acc[m, 2] += sa * (e1 * e2)
                    acc[m, 3] += sa * (e2 * e2)
        for j in range(M):
            for m in range(M):
                c = coef[k, j, m] * INV_4PI
                out[k, j, 0] += c * (acc[m, 0] + acc[m, 1])
                out[k, j, 1] += c * acc[m, 2]
                out[k, j, 2] += c * (acc[m, 0] + acc[m, 3])
    return out


@njit(cache=True, nogil=True)
def subtract_image(out, f, scale, s0, s1):
    """out[p, α, e·M + j, β] −= scale[e, j] · sign_β · F_αβ[p, e, j] for one image of the columns, F = (f1, f2;
    f2, f3) from f (P, E, M, 3) and the image's signs (s0, s1) of the column components β (bem.mesh.IMAGE_SIGNS):
    the 1/w scale, the 2×2 tensor, the image sign and the sum over images in one pass."""
    P, E, M = f.shape[0], f.shape[1], f.shape[2]
    for p in range(P):
        for e in range(E):
            for j in range(M):
                c = scale[e, j]
                n = e * M + j
                a, b, d = f[p, e, j, 0] * c, f[p, e, j, 1] * c, f[p, e, j, 2] * c
                out[p, 0, n, 0] -= a * s0
                out[p, 0, n, 1] -= b * s1
                out[p, 1, n, 0] -= b * s0
                out[p, 1, n, 1] -= d * s1
