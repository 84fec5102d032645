"""1-norm condition estimates of a factorised system and the one-line report naming its harmonic; the loop's
linear step checked for expansion.

`cond1_dense(a)`: LAPACK ?getrf + ?gecon of a whole matrix (tests and benchmarks);
`cond1_rows(...)`: a distributed lower bound from a system's rows and solves (solvers.dense.DenseSystem.cond1);
`conditioning_message(...)`: the warning line. docs/reliability.md says where they are called;
`reflection_radius(g, shift)`: the spectral radius of a harmonic's Douglas–Rachford reflection (tests and benchmarks).
"""
import numpy as np

# cond1 above this is reported as ill-conditioned: ~1/√eps, where LU loses half the digits
# (the operators' measured condition numbers: docs/performance.md §3 and "Condition estimate").
ILL_CONDITIONED = 1e8


def cond1_dense(a):
    """1-norm condition number estimate of a square matrix (LAPACK ?getrf + ?gecon); inf if singular."""
    from scipy.linalg import lapack
    a = np.asarray(a)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"cond1_dense: need a square matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        return np.inf
    dtype = np.result_type(a.dtype, np.float64)
    getrf, gecon = lapack.get_lapack_funcs(("getrf", "gecon"), (a.astype(dtype, copy=False),))
    anorm = np.abs(a).sum(axis=0).max()
    lu, piv, info = getrf(a.astype(dtype))
    if info > 0 or anorm == 0:
        return np.inf
    rcond, info = gecon(lu, anorm, norm="1")
    return np.inf if rcond == 0 else 1.0 / rcond


def cond1_rows(block, rows, shift, solve, comm, probes=3, seed=0):
    """Lower-bound estimate of cond1(S), S = H + shift·I, distributed by rows, after S is factorised.

    block: this rank's rows of H (m, n), global row indices `rows` (m,) (DenseSystem.block and .rows;
    every row on exactly one rank); solve(B) → S⁻¹ B for full right-hand sides B (m, n) on every rank
    (DenseSystem.solve, collective).
    ‖S‖₁ exactly (column sums, allreduce); ‖S⁻¹‖₁ ≥ max over probes of ‖S⁻¹b‖₁/‖b‖₁ (LINPACK-style
    probes: random ±1 vectors and the column of the largest column sum), so the result never
    overstates the condition; a singular S shows as inf or a huge value. Two smooth probes (every
    unknown 1; every second unknown 1, i.e. one slip component uniform) catch the large action of
    S⁻¹ on smooth slips (the smallest singular values of the hypersingular operator), which random
    probes miss on a/b = 2 meshes (measured: docs/performance.md, "Condition estimate").
    """
    from mpi4py import MPI
    block = np.asarray(block)
    m, n = block.shape
    v = np.ascontiguousarray(block).view(np.float64).reshape(m, n, 2) if np.iscomplexobj(block) else block[..., None]
    colsum = np.sqrt(np.einsum("ijk,ijk->ij", v, v)).sum(axis=0)      # Σ_i |S_ij| (einsum: 0.6× np.abs)
    if shift:
        diag = block[np.arange(m), rows]
        colsum[rows] += np.abs(diag + shift) - np.abs(diag)
    colsum = comm.allreduce(colsum, op=MPI.SUM)
    s_norm = float(colsum.max())
    rng = np.random.default_rng(seed)
    inv_norm = 0.0
    vectors = [rng.choice([-1.0, 1.0], size=n) for _ in range(probes)]
    vectors += [np.ones(n), np.tile([1.0, 0.0], n // 2 + 1)[:n]]
    e = np.zeros(n)
    e[int(np.argmax(colsum))] = 1.0
    vectors.append(e)
    probes_x = solve(np.stack(vectors).astype(complex))       # together: one pass over the factor
    if not np.all(np.isfinite(probes_x)):
        return np.inf
    for b, x in zip(vectors, probes_x):
        inv_norm = max(inv_norm, float(np.abs(x).sum() / np.abs(b).sum()))
    return s_norm * inv_norm


def conditioning_message(order, cond, limit=ILL_CONDITIONED):
    """One line for an ill-conditioned or singular harmonic, or None when cond <= limit."""
    if np.isfinite(cond) and cond <= limit:
        return None
    what = "singular" if not np.isfinite(cond) else "ill-conditioned"
    est = "inf" if not np.isfinite(cond) else f"{cond:.3g}"
    return (f"WARNING: harmonic k = {order}: the factorised operator is {what} (1-norm condition "
            f"estimate {est} > {limit:.0e}); results for this harmonic lose digits: refine mesh.n_front "
            f"or check the physics (a k2a at an eigenfrequency of the discrete operator?)")


def reflection_radius(g, shift):
    """Spectral radius of the Douglas–Rachford reflection 2J − I of one harmonic's linear step (solvers.friction),
    G the dense map from its right-hand side to Δu (H⁻¹; R H_F⁻¹ P for a lifted one) and shift s = γλ_k:
    J = H(H + s)⁻¹, so 2J − I = (I − sG)(I + sG)⁻¹. At most 1 when G's eigenvalues μ have Re(s̄/μ) ≥ 0 (the
    harmonic monotone for the loop); above 1 the loop's linear part expands some mode (tests and benchmarks:
    docs/performance.md, "Lifted harmonics")."""
    g = np.asarray(g)
    eye = np.eye(len(g))
    reflect = np.linalg.solve((eye + shift * g).T, (eye - shift * g).T).T
    return float(np.max(np.abs(np.linalg.eigvals(reflect))))
