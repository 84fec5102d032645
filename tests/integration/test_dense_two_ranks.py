"""bie_mpi.solvers.dense.DenseSystem on two ranks (mpirun): assembled straight into ScaLAPACK's block-cyclic
rows, solved, multiplied and condition-estimated against numpy on the same matrix; another process grid
refused."""
import textwrap

import pytest

from mpi_util import run_script_or_skip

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
    from bie_mpi.solvers import conditioning
    from bie_mpi.solvers.dense import DenseSystem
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
    if sys.argv[1] == "repeat":   # many factorisations of one size (a sweep worker's tasks): no growth
        import resource
        n_el = 400
        g = rng.standard_normal((2 * n_el, 2 * n_el)) + 4 * n_el * np.eye(2 * n_el) + 0j
        peaks = []
        for _ in range(8):
            s = DenseSystem(comm, n_el, dof, lambda lo, hi: g[dof * lo:dof * hi], real_problem=False, shift=1j)
            s.factor()
            s.solve(np.ones(2 * n_el))
            s.destroy()
            peaks.append(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
        for line in comm.gather(f"GROWTH {peaks[-1] - peaks[1]} {16 * (2 * n_el) ** 2 // comm.size}") or []:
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
        assert s.factored.handle != s.ksp.getPC().getFactorMatrix().handle   # ScaLAPACK: the PC's own factor
        b = np.arange(n) + 1j
        x = s.solve(b)
        S = h + shift * np.eye(n)
        assert np.allclose(x, np.linalg.solve(S, b), rtol=1e-10, atol=0)
        assert np.allclose(s.multiply(b), h @ b, rtol=1e-12, atol=0)
        est = conditioning.cond1_rows(s.block, s.rows, shift, s.solve, comm)
        ref = conditioning.cond1_rows(h, np.arange(n), shift, lambda v: np.linalg.solve(S, v.T).T, MPI.COMM_SELF)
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
def test_repeated_factorisations_do_not_grow_the_memory(tmp_path):
    """Six more factorisations after two of a 800-unknown system on ScaLAPACK: the peak RSS per rank grows
    by less than one matrix share (the in-place LU leaked one per factorisation: 6 shares)."""
    res = run_script_or_skip(tmp_path, _TWO_RANKS, ["repeat"])
    growth = [l.split()[1:] for l in res.stdout.splitlines() if l.startswith("GROWTH")]
    assert len(growth) == 2 and all(int(g) < int(share) for g, share in growth), growth


@pytest.mark.mpi
def test_two_ranks_refuse_another_grid(tmp_path):
    """The rows are dealt whole to the ranks: a (1 × 2) grid is refused with the option's name."""
    res = run_script_or_skip(tmp_path, _TWO_RANKS, ["bad-grid"])
    refused = [l for l in res.stdout.splitlines() if l.startswith("REFUSED")]
    assert len(refused) == 2 and all("-mat_scalapack_grid_height" in l and "(2)" in l for l in refused)
