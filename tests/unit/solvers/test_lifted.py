"""bie_mpi.solvers.lifted.LiftedSystem on one rank: a harmonic solved on a finer mesh F for the run's points C.

With identity transfers it is the run's shifted system; on the contact band's meshes of the penny (C: n_front
48, F: 64) its solution satisfies both of its defining equations, H_F Δu_F = P(b − s Δu_C) and Δu_C = R Δu_F,
and without a shift it is F's own solution (uniform traction: P carries it exactly).
"""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.bem import mesh as meshmod, transfer  # noqa: E402
from bie_mpi.bem.basis import Basis  # noqa: E402
from bie_mpi.bem.weighted_operator import WeightedOperator  # noqa: E402
from bie_mpi.solvers.dense import DenseSystem  # noqa: E402
from bie_mpi.solvers.lifted import LiftedSystem  # noqa: E402

NU = 0.25
# Direct LU of well-conditioned systems of ≤ 2300 unknowns: residuals ~1e-14 relative; 1e-10 leaves room.
SOLVE_TOL = 1e-10


def _random(n_points, seed):
    rng = np.random.default_rng(seed)
    n = 2 * n_points
    return rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n)) + 4 * n * np.eye(n)


def test_identity_transfers_give_the_shifted_system():
    h, s, n = _random(20, 1), 0.7 + 0.4j, 20
    fill = lambda lo, hi: h[2 * lo:2 * hi]
    lifted = LiftedSystem(MPI.COMM_SELF, n, fill, s, np.eye(n), np.eye(n))
    plain = DenseSystem(MPI.COMM_SELF, n, 2, fill, real_problem=False, shift=s)
    lifted.factor()
    plain.factor()
    b = np.random.default_rng(2).standard_normal((3, 2 * n)) + 0j
    for got, want in zip(lifted.solve_checked(b), plain.solve_checked(b)):
        np.testing.assert_allclose(got, want, rtol=SOLVE_TOL, atol=SOLVE_TOL * np.max(np.abs(want)))
    lifted.destroy()
    plain.destroy()


@pytest.fixture(scope="module")
def penny():
    """(C's operator, F's operator, H_F, P, R) at k2a 3 on the penny's contact band, C n_front 48, F 64."""
    ops = []
    for n_front in (48, 64):
        q = meshmod.build_quarter(1.0, n_front, 2, 0.5, 0.0, 1.0)
        ops.append(WeightedOperator(q, 3.0, NU, Basis(q, 2)))
    c, f = ops
    return (c, f, f.block(0, f.n), transfer.traction_matrix(f.points, c.mesh, c.basis),
            transfer.slip_matrix(c.points, f.mesh, f.basis))


def test_the_lifted_solution_satisfies_its_equations(penny):
    c, f, h_f, P, R = penny
    s = 1.5 + 0.8j
    lifted = LiftedSystem(MPI.COMM_SELF, f.n, lambda lo, hi: h_f[2 * lo:2 * hi], s, P, R)
    lifted.factor()
    b = c.load(1.0) * np.exp(1j * np.repeat(c.points[:, 0], 2))           # a traction varying over the crack
    du_c, h_du = lifted.solve_checked(b)
    du_f = lifted.fine(b)
    np.testing.assert_allclose(h_du, b - s * du_c, rtol=0, atol=SOLVE_TOL)
    np.testing.assert_allclose(du_c, transfer.expand(R) @ du_f, rtol=0, atol=SOLVE_TOL * np.max(np.abs(du_c)))
    traction_f = transfer.expand(P) @ (b - s * du_c)
    np.testing.assert_allclose(h_f @ du_f, traction_f, rtol=0, atol=SOLVE_TOL * np.max(np.abs(traction_f)))
    lifted.destroy()


def test_without_a_shift_it_is_the_finer_mesh_solution(penny):
    c, f, h_f, P, R = penny
    lifted = LiftedSystem(MPI.COMM_SELF, f.n, lambda lo, hi: h_f[2 * lo:2 * hi], 0.0, P, R)
    lifted.factor()
    own = np.linalg.solve(h_f, f.load(1.0))
    np.testing.assert_allclose(lifted.fine(c.load(1.0)), own, rtol=0, atol=SOLVE_TOL * np.max(np.abs(own)))
    lifted.destroy()
