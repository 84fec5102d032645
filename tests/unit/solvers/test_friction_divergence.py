"""solvers.friction.solve when the iteration diverges (issue 17, "No silent wrong results"): a
non-finite residual or Δu stops the loop at the last finite state, not converged, with the count of
finite iterations; the CLI then writes that state and exits 3 (app.cli). A fake harmonic set stands
in for the factorised operators: `apply(rhs)` is a fixed linear map for a few calls, then turns
inf / NaN (as an overflowing or broken solve would)."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.config import build_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402

COMM = MPI.COMM_SELF
N_EL, HARMONICS = 7, 4


class FakeHarmonics:
    """`apply(rhs)` → (Y, HY) = (0.5 rhs, rhs + 0.1) for `finite` calls, then `bad` (inf or NaN) in
    `which` ("both", "HY": the residual, "Y": Δu alone)."""

    def __init__(self, finite, bad=np.inf, which="both"):
        self.finite, self.bad, self.which, self.calls = finite, bad, which, 0
        self.returned = []

    def apply(self, rhs):
        self.calls += 1
        y, hy = 0.5 * rhs, rhs + 0.1
        if self.calls > self.finite:
            if self.which in ("both", "Y"):
                y = np.full_like(y, self.bad)
            if self.which in ("both", "HY"):
                hy = np.full_like(hy, self.bad)
        self.returned.append(y.copy())
        return y, hy


def options(**changes):
    """The contact options of a resolved case (defaults), silent, with `changes`."""
    c = build_case(1.0, 1.0, 0.3, contact={"harmonics": HARMONICS, "max_iter": 200, "tol": 1e-14})["contact"]
    return {**c, **changes}


def run(hset, **changes):
    grid = friction.TimeGrid(friction.odd_orders(HARMONICS))
    logged = []
    state = friction.solve(hset, grid, N_EL, 0.3, options(**changes), COMM, logged.append)
    return grid, state, logged


def finite(state):
    return all(np.all(np.isfinite(state[k])) for k in ("du_hat", "q", "y"))


@pytest.mark.parametrize("anderson", [0, 5])
@pytest.mark.parametrize("bad, which", [(np.inf, "both"), (np.nan, "both"), (np.inf, "HY"), (np.nan, "Y")])
def test_divergence_stops_at_the_last_finite_state(anderson, bad, which):
    hset = FakeHarmonics(finite=4, bad=bad, which=which)
    grid, state, logged = run(hset, anderson=anderson)
    assert hset.calls == 5                       # stopped at the first non-finite iterate
    assert state["converged"] is False
    assert state["iterations"] == 4 and len(state["history"]) == 4
    assert np.all(np.isfinite(state["history"])) and finite(state)
    # the state kept is the 4th iterate's: its Δu is what apply returned then
    np.testing.assert_array_equal(state["du_hat"], hset.returned[3].reshape(HARMONICS, N_EL, 2))
    assert state["du_hat"].shape == (HARMONICS, N_EL, 2) and state["q"].shape == (grid.nt, N_EL, 2)
    assert any("diverged" in m and "not converged" in m for m in logged), logged


def test_divergence_at_the_first_iteration_keeps_full_stick():
    """No finite iterate at all: the starting state (no slip, q = −p*), no finite iteration, residual unknown."""
    hset = FakeHarmonics(finite=0)
    grid, state, _ = run(hset)
    assert hset.calls == 1 and state["converged"] is False
    assert state["iterations"] == 0
    assert finite(state) and not np.any(state["du_hat"])
    # the loop's half-period transform and the whole period's agree to rounding
    np.testing.assert_allclose(state["q"], -grid.to_samples(friction.load_hat((HARMONICS, N_EL, 2))), rtol=0, atol=1e-14)
    assert len(state["history"]) == 1 and np.isinf(state["history"][-1])


def test_a_finite_run_to_max_iter_is_not_converged_either():
    hset = FakeHarmonics(finite=10 ** 9)
    _, state, _ = run(hset, max_iter=12)
    assert hset.calls == 12 and state["iterations"] == 12 and state["converged"] is False and finite(state)


class Scripted:
    """`apply(rhs)` → Δu = 0 and H Δu = p̂* + s_n Û (Û: harmonic 1, (1, 0) at every element), so that y(θ) =
    s_n cos θ e1 whatever the iterate: the residual is s_n / g to within 1 (|q| ≤ g), s_n = scale(n) at call n."""

    def __init__(self, scale):
        self.scale, self.calls = scale, 0

    def apply(self, rhs):
        self.calls += 1
        u = np.zeros((HARMONICS, N_EL, 2), dtype=complex)
        u[0, :, 0] = self.scale(self.calls)
        return np.zeros_like(rhs), (friction.load_hat(u.shape) + u).reshape(rhs.shape)


G, BIG = 0.3, 1e5     # s_n ≥ BIG g: the projection's share of the residual (≤ 1) is below every step scripted here


def test_a_growing_residual_stops_as_diverged():
    """s_n = BIG g · 2^(n−1): the loop stops at the first residual above DIVERGED × its best (the first one)."""
    hset = Scripted(lambda n: BIG * G * 2.0 ** (n - 1))
    _, state, logged = run(hset, max_iter=1000)
    h = state["history"]
    expected = 1 + int(np.ceil(np.log2(friction.DIVERGED)))      # 2^(n−1) first above DIVERGED: n = 8
    assert state["stopped"] == "diverged" and state["converged"] is False
    assert hset.calls == state["iterations"] == expected
    assert h[-1] > friction.DIVERGED * h[0] and np.all(h[:-1] <= friction.DIVERGED * h[0])
    assert any("exceeds" in m and "not converged" in m for m in logged), logged


def test_a_residual_that_never_falls_stops_as_stalled():
    """s_n rises slowly (1.3× over the whole run: never DIVERGED): the best stays the first, and the loop stops
    STALLED iterations after it. Plain steps (anderson 0): Anderson's extrapolation of this scripted map, whose
    residual ignores the iterate, overflows z within the run (the non-finite stop, tested above)."""
    hset = Scripted(lambda n: BIG * G * (1 + 1e-3 * n))
    _, state, logged = run(hset, max_iter=10 * friction.STALLED, anderson=0)
    assert state["stopped"] == "stalled" and state["converged"] is False
    assert hset.calls == state["iterations"] == 1 + friction.STALLED
    assert np.argmin(state["history"]) == 0
    assert any("has not fallen" in m for m in logged), logged


def test_rises_below_the_bound_do_not_stop_the_loop():
    """A residual alternating between 1 and DIVERGED / 2 times its best runs on to max_iter."""
    hset = Scripted(lambda n: BIG * G * (1.0 if n % 2 else friction.DIVERGED / 2))
    _, state, _ = run(hset, max_iter=40)
    assert state["stopped"] == "max_iter" and hset.calls == 40 and state["converged"] is False


@pytest.mark.parametrize("stopped", ["non-finite", "max_iter"])
def test_every_end_is_named(stopped):
    """(A converged loop says "converged": tests/unit/solvers/test_friction.py.)"""
    hset = FakeHarmonics(finite=2 if stopped == "non-finite" else 10 ** 9)
    _, state, _ = run(hset, max_iter=5)
    assert state["stopped"] == stopped and state["converged"] is False
