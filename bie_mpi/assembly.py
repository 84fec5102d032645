"""PETSc matrices and solvers from numpy blocks; knows PETSc, not physics.

Rows are split over the ranks by whole elements. A complex PETSc build takes the complex blocks
as they are; a real build takes the real 2×2 embedding of seed App. A, x + iy ↦ (x, y) per unknown,
a + ib ↦ [[a, −b], [b, a]]; a real block (static problem) needs no embedding in either build.

The default direct solver: LAPACK LU on one rank; on several, the MPIDense matrix converted to
MATSCALAPACK and factorised by ScaLAPACK (MPIDense has no parallel LU of its own in PETSc 3.18).
`-bie_mat_type dense|scalapack|aij` and any -ksp_*/-pc_* options override this (e.g. `-bie_mat_type
aij -pc_factor_mat_solver_type mumps`, or `-ksp_type gmres -pc_type bjacobi`).
"""
import time

import numpy as np
from petsc4py import PETSc

COMPLEX = np.iscomplexobj(np.zeros(1, dtype=PETSc.ScalarType))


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


class DenseSystem:
    """A distributed dense system (H + s I) x = b: assembled once, factorised once, solved many times.

    The rows of H this rank owns are kept (numpy) for products H y; PETSc holds H + s I for LU.
    """

    def __init__(self, comm, n_el, dof_el, fill, real_problem, shift=0.0):
        """fill(lo, hi) returns the complex rows of elements lo..hi−1 (dof_el per element);
        real_problem: those rows are real (static), so a real PETSc build needs no embedding."""
        self.comm = comm
        self.embed = (not COMPLEX) and not (real_problem and np.imag(shift) == 0)
        self.lo, self.hi = element_range(n_el, comm)
        self.block = fill(self.lo, self.hi)
        scale = 2 if self.embed else 1
        nloc = (self.hi - self.lo) * dof_el * scale
        self.n = n_el * dof_el * scale
        shifted = self.block.copy() if shift else self.block
        if shift:
            rows = np.arange(self.block.shape[0])
            shifted[rows, self.lo * dof_el + rows] += shift
        if self.embed:
            shifted = embed_real(shifted)
        elif not COMPLEX:
            shifted = shifted.real
        A = PETSc.Mat().createDense(((nloc, self.n), (nloc, self.n)), comm=comm)
        A.setUp()
        A.getDenseArray()[:, :] = shifted
        A.assemble()
        self.A = A
        self.ksp = None

    def multiply(self, y):
        """H y (unshifted) for a complex y given in full on every rank; full result on every rank."""
        return np.concatenate(self.comm.allgather(self.block @ y))

    def factor(self):
        """Set up KSP (default: LU, in place) and factorise; later solves are back-substitutions only.
        Peak memory: the numpy rows, the PETSc matrix and (several ranks) its ScaLAPACK copy during
        the conversion; the dense original is freed before the LU. Sets lu_seconds (the whole
        factorisation) and convert_seconds (its layout change alone)."""
        t_start = time.perf_counter()
        opts = PETSc.Options()
        size = self.comm.size
        mat_type = opts.getString("bie_mat_type", "scalapack" if size > 1 else "dense")
        A = self.A
        t0 = time.perf_counter()
        if mat_type == "scalapack":
            A = self.A.convert("scalapack", PETSc.Mat())
        elif mat_type == "aij":
            A = self.A.convert("aij", PETSc.Mat())
        elif mat_type != "dense":
            raise ValueError(f"-bie_mat_type {mat_type}: must be dense, scalapack or aij")
        self.convert_seconds = time.perf_counter() - t0  # row blocks → 2-D block-cyclic layout (ScaLAPACK)
        ksp = PETSc.KSP().create(comm=self.comm)
        ksp.setOperators(A)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        solver = {"scalapack": "scalapack", "aij": "mumps"}.get(mat_type, "petsc")
        pc.setFactorSolverType(solver)
        ksp.setFromOptions()
        # in place where the matrix type factorises itself: ScaLAPACK, or LAPACK on one rank (MUMPS
        # keeps its own factors; MPIDense has no LU of its own and should say so, not fail otherwise)
        own_lu = mat_type == "scalapack" or (mat_type == "dense" and size == 1)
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
        """Solve for a complex right-hand side given in full on every rank; full solution on every rank."""
        rhs = np.asarray(rhs)
        if self.embed:
            rhs = np.stack([rhs.real, rhs.imag], axis=-1).reshape(-1)
        elif not COMPLEX:
            rhs = rhs.real
        lo, hi = self.b.getOwnershipRange()
        self.b.setArray(rhs[lo:hi])
        self.ksp.solve(self.b, self.x)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise RuntimeError(f"PETSc KSP failed to solve (reason {reason})")
        parts = self.comm.allgather(self.x.getArray().copy())
        x = np.concatenate(parts)
        if self.embed:
            x = x[0::2] + 1j * x[1::2]
        return x.astype(complex)

    def destroy(self):
        for obj in (self.ksp, getattr(self, "factored", None), self.A, getattr(self, "x", None), getattr(self, "b", None)):
            if obj is not None:
                obj.destroy()
