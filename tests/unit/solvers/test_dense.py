"""bie_mpi.solvers.dense.DenseSystem on one rank: the direct solve is an in-place LU (no second n × n copy),
and an iterative KSP from the options database keeps the operator intact (in-process, COMM_SELF).
Two ranks: tests/integration/test_dense_two_ranks.py."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from bie_mpi.solvers.dense import DenseSystem  # noqa: E402

# A diagonally dominant complex 40 × 40 system: LU and GMRES both reach rounding level.
N_EL, DOF = 20, 2
SOLVE_TOL = 1e-10


def _matrix():
    rng = np.random.default_rng(1)
    n = N_EL * DOF
    return rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n)) + 4 * n * np.eye(n)


def _system(h):
    return DenseSystem(MPI.COMM_SELF, N_EL, DOF, lambda lo, hi: h[DOF * lo:DOF * hi], real_problem=False)


def test_direct_solve_factorises_in_place():
    h = _matrix()
    s = _system(h)
    s.factor()
    assert s.ksp.getType() == "preonly" and s.ksp.getPC().getType() == "lu"
    # in place: the factor is the operator itself, not a copy of it
    assert s.ksp.getPC().getFactorMatrix().handle == s.factored.handle
    assert not PETSc.Options().hasName("pc_factor_in_place")      # the options database is left as found
    b = np.arange(h.shape[0]) + 1j
    np.testing.assert_allclose(s.solve(b), np.linalg.solve(h, b), rtol=SOLVE_TOL)
    np.testing.assert_allclose(s.multiply(b), h @ b, rtol=SOLVE_TOL)   # the numpy rows stay
    s.destroy()


@pytest.mark.parametrize("options", [{"ksp_type": "gmres", "pc_type": "jacobi", "ksp_rtol": "1e-13"},
                                     {"ksp_type": "gmres", "pc_type": "lu"}])
def test_iterative_ksp_keeps_the_operator(options):
    opts = PETSc.Options()
    for k, v in options.items():
        opts.setValue(k, v)
    try:
        h = _matrix()
        s = _system(h)
        s.factor()
        assert s.ksp.getType() == "gmres"
        if options["pc_type"] == "lu":   # GMRES applies the operator: its LU must be a separate matrix
            assert s.ksp.getPC().getFactorMatrix().handle != s.factored.handle
        b = np.arange(h.shape[0]) + 1j
        np.testing.assert_allclose(s.solve(b), np.linalg.solve(h, b), rtol=SOLVE_TOL)
        s.destroy()
    finally:
        for k in options:
            opts.delValue(k)
