"""Every solve checked (issue 17, "No silent wrong results"): DenseSystem.solve_checked on the boundary-element
operator of a small penny (one rank). The direct LU leaves residuals ~1e-15, six orders below
SOLVE_RTOL = 1e-9; an inexact solve put in its place by PETSc options (GMRES/Jacobi at -ksp_rtol 1e-3,
or a KSP stopped after 5 iterations) is a one-line SolveError, also through HarmonicSet.apply."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.bem.operator import Operator  # noqa: E402
from bie_mpi.config import build_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.dense import SOLVE_RTOL, DenseSystem, SolveError  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402

COMM = MPI.COMM_SELF
MESH = {"n_front": 32, "band_rings": 2}
# The LU's relative residual here (23 elements; measured: 4.1e-16 to 5.4e-16 for k2a = 0, 1, 5 and
# shifts 0, γλ_1): backward stable; 1e-13 leaves room for another BLAS and stays 4 orders below SOLVE_RTOL.
LU_RESIDUAL = 1e-13
INEXACT = {"ksp_type": "gmres", "pc_type": "jacobi", "ksp_rtol": "1e-3"}
GIVES_UP = {"ksp_type": "gmres", "pc_type": "jacobi", "ksp_max_it": "5", "ksp_rtol": "1e-14"}


@pytest.fixture
def options(request):
    """PETSc options set for one test and removed after it."""
    opts = PETSc.Options()
    for k, v in request.param.items():
        opts.setValue(k, v)
    yield request.param
    for k in request.param:
        opts.delValue(k)


def _system(st, k2a, shift=0.0):
    op = Operator(st.mesh, k2a, st.mat.nu)
    s = DenseSystem(COMM, st.mesh.n, 2, op.block, real_problem=(k2a == 0), shift=shift)
    s.factor()
    return s


def _rhs(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=2 * n) + 1j * rng.normal(size=2 * n)


@pytest.fixture(scope="module")
def st():
    return Setting(build_case(1.0, 1.0, 0.3, mesh=MESH, contact={"harmonics": 4}))


@pytest.mark.parametrize("k2a", [0.0, 1.0, 5.0])
@pytest.mark.parametrize("shifted", [False, True])
def test_lu_residual_far_below_the_threshold(st, k2a, shifted):
    shift = complex(st.case["contact"]["step"] * friction.TimeGrid(friction.odd_orders(4)).rate[0]) if shifted else 0.0
    s = _system(st, k2a, shift)
    b = _rhs(st.mesh.n)
    x, hx = s.solve_checked(b)
    res = np.linalg.norm(s.multiply(x) + shift * x - b) / np.linalg.norm(b)     # the true residual
    assert res < LU_RESIDUAL < SOLVE_RTOL, res
    assert np.linalg.norm(hx - s.multiply(x)) / np.linalg.norm(b) < LU_RESIDUAL   # H x = b − s x, checked
    zero_x, _ = s.solve_checked(np.zeros_like(b))          # a zero right-hand side: no division by zero
    assert not np.any(zero_x)
    s.destroy()


@pytest.mark.parametrize("options", [INEXACT], indirect=True)
def test_inexact_solve_is_a_one_line_solve_error(st, options):
    s = _system(st, 1.0)
    with pytest.raises(SolveError) as info:
        s.solve_checked(_rhs(st.mesh.n))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("linear solve residual ||Sx - b||/||b|| = ")
    assert msg.split(" = ")[1].split(" > ")[1].startswith("1e-09 (gmres/jacobi)"), msg
    measured = float(msg.split(" = ")[1].split(" > ")[0])
    assert SOLVE_RTOL < measured < 1e-1, measured
    b = _rhs(st.mesh.n)
    x = s.solve(b)                                   # the probes' estimate against the true residual
    true = np.linalg.norm(s.multiply(x) - b) / np.linalg.norm(b)
    w_h, w_h_h = s._probes()                          # Wᴴ and Wᴴ H
    est = np.sqrt(np.mean(np.abs(w_h_h @ x - w_h @ b) ** 2)) / np.linalg.norm(b)
    assert 0.1 * true < est < 10 * true, (est, true)
    s.destroy()


@pytest.mark.parametrize("options", [GIVES_UP], indirect=True)
def test_ksp_that_gives_up_is_a_one_line_solve_error(st, options):
    s = _system(st, 1.0)
    with pytest.raises(SolveError) as info:
        s.solve_checked(_rhs(st.mesh.n))
    assert str(info.value) == ("PETSc KSP failed to solve (converged reason -3, gmres/jacobi): check the -ksp_* / "
                               "-pc_* options")
    s.destroy()


@pytest.mark.parametrize("options", [INEXACT], indirect=True)
def test_harmonic_set_names_the_harmonic(st, options):
    c = st.case["contact"]
    grid = friction.TimeGrid(friction.odd_orders(c["harmonics"]))
    hset = HarmonicSet(COMM, st.operator, st.mesh.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders), free=True)
    rhs = np.stack([_rhs(st.mesh.n, seed) for seed in range(len(grid.orders))])
    with pytest.raises(SolveError, match=r"^harmonic k = 1: linear solve residual .* > 1e-09 \(gmres/jacobi\)"):
        hset.apply(rhs)
    with pytest.raises(SolveError, match=r"^no-contact solve: linear solve residual "):
        hset.solve_free(rhs[0])
    hset.destroy()
