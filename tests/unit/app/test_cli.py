"""app.cli.why_not_converged: the exit-3 line names how the friction loop ended (convergence attr `stopped`)."""
import pytest

from bie_mpi.app.cli import why_not_converged
from bie_mpi.solvers import friction

CONTACT = {"tol": 3e-5, "max_iter": 3000}


@pytest.mark.parametrize("stopped, words", [
    ("non-finite", "diverged after 12 finite iterations (a non-finite residual)"),
    ("diverged", f"diverged after 12 iterations (its residual grew past {friction.DIVERGED:g} × its best)"),
    ("stalled", f"stalled after 12 iterations (its best residual had not fallen in {friction.STALLED})"),
    ("max_iter", "did not reach contact.tol = 3e-05 in contact.max_iter = 3000 iterations"),
    (None, "did not reach contact.tol = 3e-05 in contact.max_iter = 3000 iterations"),   # a file without the attr
])
def test_the_line_names_the_stop(stopped, words):
    conv = {"iterations": 12, "converged": False, **({} if stopped is None else {"stopped": stopped})}
    assert why_not_converged(CONTACT, conv) == words
