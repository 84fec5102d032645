"""PETSc matrices and solvers from numpy blocks; knows PETSc, not physics.

Rows are split over the ranks by whole elements (DenseSystem). A complex PETSc build takes the
complex blocks as they are; a real build takes the real 2×2 embedding of seed App. A,
x + iy ↦ (x, y) per unknown, a + ib ↦ [[a, −b], [b, a]]; a real block (static problem) needs no
embedding in either build.

The default direct solver: LAPACK LU on one rank; on several, ScaLAPACK on a MATSCALAPACK matrix
assembled in its own block-cyclic row layout (MPIDense has no parallel LU of its own in PETSc 3.18).
`-bie_mat_type dense|scalapack|aij` and any -ksp_*/-pc_* options override this (e.g. `-bie_mat_type
aij -pc_factor_mat_solver_type mumps`, or `-ksp_type gmres -pc_type bjacobi`).
"""
import time

import numpy as np
from petsc4py import PETSc

from . import conditioning

COMPLEX = np.iscomplexobj(np.zeros(1, dtype=PETSc.ScalarType))
# Largest relative residual ‖(H + sI)x − b‖₂/‖b‖₂ a checked solve may leave. The LU is backward
# stable: its residual is ~n·ε·‖S‖‖x‖/‖b‖, 1e-15..1e-13 here (docs/reliability.md, "Every solve
# checked"); an inexact solve that PETSc options put in its place (another preconditioner, a
# Krylov method stopped at -ksp_rtol 1e-5 or -ksp_max_it) leaves 1e-6..1e-1 and is refused.
SOLVE_RTOL = 1e-9
# Random probes of the residual check (solve_checked): with 4 complex Gaussian probes the estimate
# falls below ‖e‖/10 with probability ~1e-7 and below ‖e‖/1000 ~1e-23, far from mistaking an
# inexact solve (residual ≥ 1e-6, 1000 × SOLVE_RTOL) for the LU (1e-13); fixed seed: reproducible.
PROBES, PROBE_SEED = 4, 20261217


class SolveError(RuntimeError):
    """A linear solve failed or left a residual above SOLVE_RTOL; raised alike on every rank of the system."""


def element_range(n_el, comm):
    """Contiguous block of elements owned by this rank: (lo, hi)."""
    size, rank = comm.size, comm.rank
    base, extra = divmod(n_el, size)
    lo = rank * base + min(rank, extra)
    return lo, lo + base + (1 if rank < extra else 0)


def embed_real(block):
    """Real 2×2 embedding of a complex block (m, n) → (2m, 2n)."""
    m, n = block.shape
    out = np.empty((m, 2, n, 2))
    out[:, 0, :, 0] = block.real
    out[:, 0, :, 1] = -block.imag
    out[:, 1, :, 0] = block.imag
    out[:, 1, :, 1] = block.real
    return out.reshape(2 * m, 2 * n)


def lu_flops(n):
    """Floating-point operations of the LU of an n × n PETSc matrix: (8/3) n³ complex, (2/3) n³ real."""
    return (8.0 / 3.0 if COMPLEX else 2.0 / 3.0) * float(n) ** 3


def _factor_in_place(pc):
    """PCFactorSetUseInPlace (not wrapped by petsc4py 3.18), through the options database: the LU
    overwrites the operator instead of a second n × n copy. Only for preonly + LU, where the operator
    itself is never applied; `-pc_factor_in_place false` on the command line keeps the copy."""
    opts = PETSc.Options()
    if opts.hasName("pc_factor_in_place"):
        return
    opts.setValue("pc_factor_in_place", "true")
    try:
        pc.setFromOptions()
    finally:
        opts.delValue("pc_factor_in_place")


def _element_runs(elements):
    """Split sorted element indices into runs of consecutive ones: [(lo, hi), ...]."""
    if len(elements) == 0:
        return []
    breaks = np.nonzero(np.diff(elements) != 1)[0] + 1
    return [(int(r[0]), int(r[-1]) + 1) for r in np.split(elements, breaks)]


def _rows_of(fill, elements, dof_el, n):
    """The complex rows (dof_el · len(elements), n) of the sorted elements, fill(lo, hi) per run of
    consecutive ones written into one array (a single run: fill's own array, no copy)."""
    runs = _element_runs(elements)
    if len(runs) == 1:
        return fill(*runs[0])
    out = np.empty((dof_el * len(elements), n), dtype=complex)
    start = 0
    for lo, hi in runs:
        out[start:start + dof_el * (hi - lo)] = fill(lo, hi)
        start += dof_el * (hi - lo)
    return out


def _scalapack_matrix(comm, n):
    """An n × n MATSCALAPACK on a (ranks × 1) process grid, and the PETSc rows this rank holds: whole
    rows in blocks of 64 dealt round the ranks (block-cyclic), the layout ScaLAPACK's LU works in, so
    the rows are assembled where they are factorised (no redistribution before the LU)."""
    opts = PETSc.Options()
    if opts.hasName("mat_scalapack_grid_height") and opts.getInt("mat_scalapack_grid_height") != comm.size:
        raise ValueError(f"-mat_scalapack_grid_height: bie_mpi deals whole rows to the ranks, so it must be "
                         f"the number of ranks ({comm.size})")
    opts.setValue("mat_scalapack_grid_height", comm.size)
    try:
        A = PETSc.Mat().create(comm=comm)
        A.setSizes(((PETSc.DECIDE, n), (PETSc.DECIDE, n)))
        A.setType("scalapack")
        A.setUp()
    finally:
        opts.delValue("mat_scalapack_grid_height")
    rows, cols = A.getOwnershipIS()
    if cols.getSize() != n:   # a grid made earlier on this communicator with another shape
        raise RuntimeError("MATSCALAPACK grid is not (ranks × 1) on this communicator")
    return A, rows.getIndices().copy()


class DenseSystem:
    """A distributed dense system (H + s I) x = b: assembled once, factorised once, solved many times.

    The rows of H this rank owns are kept (numpy) for products H y; PETSc holds H + s I for LU.
    Which rows a rank owns is the solver's layout: with ScaLAPACK (the default on several ranks) the
    block-cyclic rows of its process grid, assembled straight into the MATSCALAPACK matrix (no
    conversion before the LU); otherwise one contiguous block of whole elements (element_range).
    """

    def __init__(self, comm, n_el, dof_el, fill, real_problem, shift=0.0, rows_from=None):
        """fill(lo, hi) returns the complex rows of elements lo..hi−1 (dof_el per element);
        real_problem: those rows are real (static), so a real PETSc build needs no embedding;
        rows_from: a DenseSystem of the same H on the same ranks whose numpy rows this one shares."""
        self.comm, self.shift = comm, shift
        self.embed = (not COMPLEX) and not (real_problem and np.imag(shift) == 0)
        per = dof_el * (2 if self.embed else 1)      # PETSc rows per element
        self.n = n_el * per
        size = comm.size
        self.mat_type = PETSc.Options().getString("bie_mat_type", "scalapack" if size > 1 else "dense")
        if self.mat_type not in ("dense", "scalapack", "aij"):
            raise ValueError(f"-bie_mat_type {self.mat_type}: must be dense, scalapack or aij")
        if self.mat_type == "scalapack":
            A, petsc_rows = _scalapack_matrix(comm, self.n)
            elements = np.unique(petsc_rows // per)
            if not np.array_equal(petsc_rows, (elements[:, None] * per + np.arange(per)).ravel()):
                raise ValueError(f"-mat_scalapack_block_sizes: the row block must hold whole elements "
                                 f"(a multiple of {per} rows)")
        else:
            lo, hi = element_range(n_el, comm)
            elements = np.arange(lo, hi)
        # the complex rows of H held here: global unknown indices 2p + α of the elements p
        self.rows = (elements[:, None] * dof_el + np.arange(dof_el)).ravel()
        self.all_rows = comm.allgather(self.rows)
        if rows_from is not None and np.array_equal(rows_from.rows, self.rows):
            self.block = rows_from.block
        else:
            self.block = _rows_of(fill, elements, dof_el, n_el * dof_el)
        shifted = self.block.copy() if shift else self.block
        if shift:
            shifted[np.arange(len(self.rows)), self.rows] += shift
        if self.embed:
            shifted = embed_real(shifted)
        elif not COMPLEX:
            shifted = shifted.real
        if self.mat_type == "scalapack":
            A.setValues(petsc_rows, np.arange(self.n, dtype=PETSc.IntType),
                        np.ascontiguousarray(shifted, dtype=PETSc.ScalarType))
        else:
            nloc = len(elements) * per
            A = PETSc.Mat().createDense(((nloc, self.n), (nloc, self.n)), comm=comm)
            A.setUp()
            A.getDenseArray()[:, :] = shifted
        A.assemble()
        self.A = A
        self.ksp = None
        self._probe = None

    def multiply(self, y):
        """H y (unshifted) for a complex y given in full on every rank; full result on every rank."""
        out = np.empty(self.block.shape[1], dtype=complex)
        for rows, part in zip(self.all_rows, self.comm.allgather(self.block @ y)):
            out[rows] = part
        return out

    def factor(self):
        """Set up KSP (default: LU, in place) and factorise; later solves are back-substitutions only.
        With -bie_mat_type aij the dense matrix is first converted and the original freed before the
        LU. Sets lu_seconds (the whole factorisation, a conversion included)."""
        t_start = time.perf_counter()
        A = self.A
        if self.mat_type == "aij":
            A = self.A.convert("aij", PETSc.Mat())
        ksp = PETSc.KSP().create(comm=self.comm)
        ksp.setOperators(A)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        solver = {"scalapack": "scalapack", "aij": "mumps"}.get(self.mat_type, "petsc")
        pc.setFactorSolverType(solver)
        ksp.setFromOptions()
        # in place for LAPACK on one rank (MUMPS keeps its own factors; MPIDense has no LU of its own
        # and should say so, not fail otherwise). Not for ScaLAPACK: PETSc 3.18's in-place LU there
        # lowered no measured peak and leaked a matrix-sized buffer per factorisation (a sweep
        # worker grew by 12 MB a task: docs/performance.md, "Memory model")
        own_lu = self.mat_type == "dense" and self.comm.size == 1
        if own_lu and ksp.getType() == "preonly" and pc.getType() == "lu" and pc.getFactorSolverType() == solver:
            _factor_in_place(pc)
        if A is not self.A:  # the factorisation lives in the converted copy: free the dense original first
            self.A.destroy()
            self.A = None
        ksp.setUp()
        self.factored = A
        self.ksp = ksp
        self.lu_seconds = time.perf_counter() - t_start
        self.x, self.b = A.createVecs()

    def solve(self, rhs):
        """Solve for a complex right-hand side given in full on every rank, (n,), or several at once,
        (m, n); the full solution(s) on every rank. Several right-hand sides of a direct LU on one rank
        go through the factor's MatMatSolve together: one pass over the factor for all of them
        (measured: 2 for 1.1× the time of 1, docs/performance.md, "The projection loop")."""
        rhs = np.asarray(rhs)
        if rhs.ndim == 2:
            if rhs.shape[0] > 1 and self.comm.size == 1 and self._direct():
                return self._mat_solve(rhs)
            return np.stack([self.solve(r) for r in rhs])
        lo, hi = self.b.getOwnershipRange()
        self.b.setArray(self._petsc_rhs(rhs)[lo:hi])
        self.ksp.solve(self.b, self.x)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise SolveError(f"PETSc KSP failed to solve (converged reason {reason}, "
                             f"{self.ksp.getType()}/{self.ksp.getPC().getType()}): check the -ksp_* / -pc_* options")
        parts = self.comm.allgather(self.x.getArray().copy())
        return self._complex(np.concatenate(parts))

    def _direct(self):  # the KSP is the LU alone (preonly + lu): its factor may be applied directly
        return self.ksp.getType() == "preonly" and self.ksp.getPC().getType() == "lu"

    def _petsc_rhs(self, rhs):
        """The complex right-hand side(s) (..., n) as PETSc scalars (real builds: embedded or real part)."""
        if self.embed:
            return np.stack([rhs.real, rhs.imag], axis=-1).reshape(rhs.shape[:-1] + (-1,))
        return rhs if COMPLEX else rhs.real

    def _complex(self, x):
        """PETSc solution(s) (..., n) back to complex."""
        if self.embed:
            x = x[..., 0::2] + 1j * x[..., 1::2]
        return x.astype(complex)

    def _mat_solve(self, rhs):
        """X = S⁻¹ B for the rows of rhs (m, n) together (one rank: MatMatSolve of the LU factor)."""
        b = np.asfortranarray(self._petsc_rhs(rhs).T, dtype=PETSc.ScalarType)
        B, X = (PETSc.Mat().createDense(b.shape, array=a, comm=self.comm) for a in (b, np.zeros_like(b)))
        B.assemble()
        X.assemble()
        try:
            self.ksp.getPC().getFactorMatrix().matSolve(B, X)
            x = X.getDenseArray().T.copy()
        finally:
            B.destroy()
            X.destroy()
        return self._complex(x)

    def cond1(self):
        """Lower-bound 1-norm condition estimate of the factorised H + s I (collective; 6 solves):
        solvers.conditioning.cond1_rows on the rows this rank holds."""
        return conditioning.cond1_rows(self.block, self.rows, self.shift, self.solve, self.comm)

    def _probes(self):
        """(Wᴴ, Wᴴ H) for PROBES fixed complex Gaussian vectors w_i (E|w_ij|² = 1), built on first use
        (collective: one product with this rank's rows and an allreduce)."""
        if self._probe is None:
            w = np.random.default_rng(PROBE_SEED).normal(size=(2, PROBES, self.block.shape[1])) / np.sqrt(2.0)
            wh = w[0] - 1j * w[1]
            self._probe = (wh, self.comm.allreduce(wh[:, self.rows] @ self.block))
        return self._probe

    def solve_checked(self, rhs):
        """(x, H x) for right-hand side(s) (n,) or (m, n) given in full on every rank, with the residual
        checked: SolveError (on every rank alike: the vectors are whole on each) above SOLVE_RTOL.

        The residual e = S x − b is measured through PROBES random projections, c_i = (wᵢᴴ S) x − wᵢᴴ b,
        ‖e‖ ≈ (mean |c_i|²)^½ (E|c_i|² = ‖e‖²): O(n) per solve instead of a product with H; H x is then
        b − s x, exact to the checked residual."""
        rhs = np.asarray(rhs)
        x = self.solve(rhs)
        wh, whh = self._probes()
        c = (whh @ x.T + self.shift * (wh @ x.T) - wh @ rhs.T).reshape(PROBES, -1)
        norm = np.linalg.norm(rhs.reshape(c.shape[1], -1), axis=1)
        res = np.sqrt(np.mean(np.abs(c) ** 2, axis=0)) / np.where(norm > 0, norm, 1.0)
        worst = float(np.max(res))
        if not worst <= SOLVE_RTOL:
            raise SolveError(f"linear solve residual ||Sx - b||/||b|| = {worst:.2e} > {SOLVE_RTOL:g} "
                             f"({self.ksp.getType()}/{self.ksp.getPC().getType()}): the PETSc options replace the "
                             f"direct LU by an inexact solve; remove them (or tighten -ksp_rtol)")
        return x, rhs - self.shift * x

    def destroy(self):
        for obj in (self.ksp, getattr(self, "factored", None), self.A, getattr(self, "x", None), getattr(self, "b", None)):
            if obj is not None:
                obj.destroy()
