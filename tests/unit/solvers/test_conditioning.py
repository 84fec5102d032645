"""bie_mpi.solvers.conditioning on one rank: the dense 1-norm condition estimate (LAPACK ?gecon), the
distributed row estimator, and the one-line conditioning message."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build; mpi4py below)
import numpy as np
import pytest
from mpi4py import MPI

from bie_mpi.solvers import conditioning


def test_cond1_dense():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(40, 40)) + 1j * rng.normal(size=(40, 40))
    exact = np.linalg.cond(a, 1)
    est = conditioning.cond1_dense(a)
    assert exact / 3 <= est <= exact * 1.0000001
    singular = a.copy()
    singular[:, 3] = singular[:, 5]
    assert conditioning.cond1_dense(singular) > 1e13 or not np.isfinite(conditioning.cond1_dense(singular))
    assert conditioning.cond1_dense(np.zeros((3, 3))) == np.inf
    assert conditioning.conditioning_message(3, 1e3) is None
    msg = conditioning.conditioning_message(5, 1e12)
    assert "harmonic k = 5" in msg and "1e+12" in msg and "\n" not in msg
    assert "singular" in conditioning.conditioning_message(1, np.inf)


def test_cond1_rows_serial():
    """The distributed estimator on one rank: a lower bound of cond1, within a factor of a few."""
    rng = np.random.default_rng(2)
    h = rng.normal(size=(30, 30)) + 1j * rng.normal(size=(30, 30))
    shift = 0.5 + 2j
    s = h + shift * np.eye(30)
    solve = lambda b: np.linalg.solve(s, b.T).T  # noqa: E731  (b: the probes, (m, n))
    est = conditioning.cond1_rows(h, np.arange(30), shift, solve, MPI.COMM_SELF)
    exact = np.linalg.cond(s, 1)
    assert exact / 10 <= est <= exact * (1 + 1e-12)
    # rows held out of order (ScaLAPACK's block-cyclic rows): the same estimate
    perm = rng.permutation(30)
    assert conditioning.cond1_rows(h[perm], perm, shift, solve, MPI.COMM_SELF) == pytest.approx(est, rel=1e-12)
