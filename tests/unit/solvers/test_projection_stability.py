"""Stability where methods fail: the seed's plain fixed-point projection (projection_baseline) against
the shipped Douglas–Rachford/Anderson loop (friction.solve) on the same harmonic-balance problem.

(a) at k2a = 1, g = 0.9 the plain scheme fails at every step γ tried (unstable steps diverge, the
stable small step crawls) while the shipped loop converges in far fewer iterations; (b) the shipped
loop's iterations stay bounded over k2a and g with its one fixed step; (c) where the plain scheme
converges it reaches the shipped loop's fixed point. Penny, n_front = 64 (quarter: 95 elements),
K = 8 odd harmonics, one rank.
"""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.config import build_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers import projection_baseline  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402

COMM = MPI.COMM_SELF
K2A = (0.05, 1.0, 3.0, 5.0)
G = (0.02, 0.3, 0.9)
TOL = 1e-8
# Iterations granted to the plain scheme in (a): over 4× what the shipped loop needs there (115).
PLAIN_BUDGET = 500
FAR_FEWER = 4
# (a) a failure is not a near miss: at the stop the plain residual is still this factor above tol.
FAR_FROM_TOL = 100.0
# (b) the shipped loop (contact.step auto: γ = 0.5 + k2a/2, Anderson 5) took 39–182 iterations on this
# grid (γ = 1 for every setting: 35–181; ≤ 408 at n_front 256, K = 16: README); 250 bounds it with room for
# rounding-order changes.
SHIPPED_BOUND = 250
# (c) both loops stop at max|y − q|/g < 1e-8; the tractions then agree to that residual amplified by
# the stick set's conditioning, the SIFs (area averages of Δu) closer: measured here ≤ 1.0e-7 of g and
# ≤ 1.5e-9 of max|K| (≤ 6.2e-7 and 5.1e-9 at n_front 128, K = 16): the bounds leave ~100× margin.
SAME_Q = 1e-5
SAME_K = 1e-7


def make_case(k2a):
    """The penny at k2a with kτ = 0.3, q_n = 1, K = 8 harmonics, stopping at TOL (silent loop)."""
    return build_case(1.0, k2a, 0.3, mesh={"n_front": 64}, contact={"harmonics": 8, "tol": TOL})


@pytest.fixture(scope="module")
def problems():
    """Per k2a: setting, time grid, the shifted set (shipped loop) and the unshifted set (baseline)."""
    out = {}
    for k2a in K2A:
        st = Setting(make_case(k2a))
        c = st.case["contact"]
        grid = friction.TimeGrid(odd_orders(c["harmonics"]))
        shifted = HarmonicSet(COMM, st.operator, st.mesh.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders))
        plain = HarmonicSet(COMM, st.operator, st.mesh.n, grid.orders, 0 * grid.rate, st.closed_orders(grid.orders))
        out[k2a] = (st, grid, shifted, plain)
    yield out
    for _, _, shifted, plain in out.values():
        shifted.destroy()
        plain.destroy()


@pytest.fixture(scope="module")
def shipped(problems):
    """The shipped loop at every (k2a, g)."""
    runs = {}
    for k2a, (st, grid, shifted, _) in problems.items():
        for g in G:
            runs[k2a, g] = friction.solve(shifted, grid, st.mesh.n, g, st.case["contact"], COMM, lambda m: None)
    return runs


def plain_run(problems, k2a, g, gamma, max_iter):
    st, grid, _, plain = problems[k2a]
    opts = dict(st.case["contact"], step=gamma, max_iter=max_iter)
    return projection_baseline.solve(plain, grid, st.mesh.n, g, opts, COMM, lambda m: None)


@pytest.mark.parametrize("gamma", [0.05, 0.25, 1.0, 4.0])
def test_plain_projection_fails_where_shipped_converges(problems, shipped, gamma):
    """k2a = 1, g = 0.9: no γ gives the plain scheme convergence in PLAIN_BUDGET iterations (γ ≥ 0.25
    is unstable on the stuck modes, γ = 0.05 is inside the stable range γc < Δθ and crawls); the
    shipped loop converges in at most PLAIN_BUDGET / FAR_FEWER. The plain residual stays within the
    projection's bound (1 + g)/g: failure shows as a stall or a climb, never a blow-up."""
    g = 0.9
    state = plain_run(problems, 1.0, g, gamma, PLAIN_BUDGET)
    h = state["history"]
    assert not state["converged"]
    assert h[-1] > FAR_FROM_TOL * TOL
    assert np.all(h <= (1 + g) / g)
    if state["diverged"]:                                   # stopped early: the residual climbed back
        assert h[-1] > projection_baseline.DIVERGED * h.min()
    else:
        assert state["iterations"] == PLAIN_BUDGET
    ref = shipped[1.0, g]
    assert ref["converged"] and ref["iterations"] * FAR_FEWER <= PLAIN_BUDGET


def test_shipped_iterations_bounded(shipped):
    """The shipped step (auto, by k2a) and Anderson(5) for every k2a and g: converged within SHIPPED_BOUND."""
    its = {key: s["iterations"] for key, s in shipped.items()}
    assert all(s["converged"] for s in shipped.values()), its
    assert max(its.values()) <= SHIPPED_BOUND, its


@pytest.mark.parametrize("k2a, g, gamma", [(0.05, 0.3, 0.25), (1.0, 0.02, 1.0), (3.0, 0.3, 1.0)])
def test_plain_converges_to_shipped_fixed_point(problems, shipped, k2a, g, gamma):
    """Where the plain scheme converges, it finds the shipped loop's tractions and SIFs."""
    st, grid, _, _ = problems[k2a]
    state = plain_run(problems, k2a, g, gamma, st.case["contact"]["max_iter"])
    ref = shipped[k2a, g]
    assert state["converged"] and ref["converged"]
    assert np.max(np.abs(state["q"] - ref["q"])) < SAME_Q * g
    peak = lambda s: np.stack([grid.peak(grid.to_samples(kh)) for kh in st.sif(s["du_hat"])])
    k_plain, k_ref = peak(state), peak(ref)
    assert np.max(np.abs(k_plain - k_ref)) < SAME_K * np.max(k_ref)
