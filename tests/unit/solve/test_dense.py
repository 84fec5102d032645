"""assembly.DenseSystem on one rank: the direct solve is an in-place LU (no second n × n copy),
and an iterative KSP from the options database keeps the operator intact (in-process, COMM_SELF);
on two ranks (mpirun): assembled straight into ScaLAPACK's block-cyclic rows."""
import textwrap

import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from bie_mpi.solve.dense import DenseSystem  # noqa: E402
from mpi_util import run_script_or_skip  # noqa: E402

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


# On two ranks the default is ScaLAPACK on a matrix assembled in its own block-cyclic rows: check the
# layout (every row on one rank, in 64-row blocks of whole elements), the solve, the products and the
# distributed condition estimate against numpy on the same matrix, with and without a shift.
_TWO_RANKS = textwrap.dedent(
    """
    import sys
    import bie_mpi
    import numpy as np
    import petsc4py
    petsc4py.init([])
    from mpi4py import MPI
    from petsc4py import PETSc
    from bie_mpi.solve import conditioning
    from bie_mpi.solve.dense import DenseSystem
    comm = MPI.COMM_WORLD
    n_el, dof = 101, 2
    n = n_el * dof
    rng = np.random.default_rng(3)
    h = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n)) + 4 * n * np.eye(n)
    if sys.argv[1] == "bad-grid":
        msg = "ACCEPTED"
        PETSc.Options().setValue("mat_scalapack_grid_height", 1)
        try:
            DenseSystem(comm, n_el, dof, lambda lo, hi: h[dof * lo:dof * hi], real_problem=False)
        except ValueError as exc:
            msg = f"REFUSED {exc}"
        for line in comm.gather(msg) or []:
            print(line)
        sys.exit(0)
    for shift in (0.0, 0.5 + 2j):
        s = DenseSystem(comm, n_el, dof, lambda lo, hi: h[dof * lo:dof * hi], real_problem=False, shift=shift)
        assert s.A.getType() == "scalapack"
        rows = np.concatenate(comm.allgather(s.rows))
        assert np.array_equal(np.sort(rows), np.arange(n))            # every row once
        per = 2 * dof if s.embed else dof                             # PETSc rows per element
        block = 64 // per * dof                                       # complex rows per 64 PETSc rows
        assert np.array_equal(s.rows, [i for i in range(n) if (i // block) % comm.size == comm.rank])
        s.factor()
        assert s.factored.handle == s.ksp.getPC().getFactorMatrix().handle
        b = np.arange(n) + 1j
        x = s.solve(b)
        S = h + shift * np.eye(n)
        assert np.allclose(x, np.linalg.solve(S, b), rtol=1e-10, atol=0)
        assert np.allclose(s.multiply(b), h @ b, rtol=1e-12, atol=0)
        est = conditioning.cond1_rows(s.block, s.rows, shift, s.solve, comm)
        ref = conditioning.cond1_rows(h, np.arange(n), shift, lambda v: np.linalg.solve(S, v), MPI.COMM_SELF)
        assert abs(est / ref - 1) < 1e-9, (est, ref)
        s.destroy()
    for line in comm.gather(f"OK {comm.rank}") or []:
        print(line)
    """
)


@pytest.mark.mpi
@pytest.mark.parametrize("scalar", ["complex", "real"])
def test_two_ranks_assemble_in_the_scalapack_layout(tmp_path, scalar):
    res = run_script_or_skip(tmp_path, _TWO_RANKS, ["check"], scalar=scalar)
    assert sorted(l for l in res.stdout.splitlines() if l.startswith("OK")) == ["OK 0", "OK 1"]


@pytest.mark.mpi
def test_two_ranks_refuse_another_grid(tmp_path):
    """The rows are dealt whole to the ranks: a (1 × 2) grid is refused with the option's name."""
    res = run_script_or_skip(tmp_path, _TWO_RANKS, ["bad-grid"])
    refused = [l for l in res.stdout.splitlines() if l.startswith("REFUSED")]
    assert len(refused) == 2 and all("-mat_scalapack_grid_height" in l and "(2)" in l for l in refused)
