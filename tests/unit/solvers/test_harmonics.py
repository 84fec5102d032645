"""bie_mpi.solvers.harmonics.HarmonicSet on one rank (COMM_SELF), small penny (n_front 32, 2 band rings:
23 quarter elements): apply against direct numpy solves of H_k + shift_k I, the impedance closure of
unresolved harmonics, the shared rows at k2a = 0, and solve_free."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.bem.operator import Operator  # noqa: E402
from bie_mpi.config import build_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
from bie_mpi.config.schema import EDGE_KS  # noqa: E402
from bie_mpi.solvers.closure import closed_orders  # noqa: E402
from bie_mpi.solvers.harmonics import ClosureStack, HarmonicSet, ImpedanceSystem  # noqa: E402

COMM = MPI.COMM_SELF
MESH = {"n_front": 32, "band_rings": 2}
# PETSc's LU and numpy's (both LAPACK getrf, partial pivoting) on the same S_k, cond1 ≤ 15 here:
# they agree to ~cond·eps ≈ 3e-15 (measured ≤ 4e-17 in the complex build, 1.4e-15 in the real one,
# which solves the 2×2 real embedding); 1e-11 is far above rounding and far below any wrong shift.
SOLVE_TOL = 1e-11
# The closure is one complex division and one product, done the same way here: rounding only
# (measured: identical).
CLOSURE_TOL = 1e-15
# k2a = 0.5, 8 harmonics, min_ppw = 10: k = 1, 3, 5 resolved (57, 19, 11.4 elements per wavelength),
# k = 7 … 15 take the closure (8.2 … 3.8).
K2A, HARMONICS, RESOLVED = 0.5, 8, [0, 1, 2]


def _setting(k2a, **contact):
    return Setting(build_case(1.0, k2a, 0.3, mesh=MESH, contact={"harmonics": HARMONICS, **contact}))


def _set(st, shift_scale=1.0, min_ppw=None, free=False):
    c = st.case["contact"]
    grid = friction.TimeGrid(odd_orders(c["harmonics"]))
    shifts = shift_scale * c["step"] * grid.rate
    closed = st.closed_orders(grid.orders) if min_ppw is None else closed_orders(
        st.mesh.points_per_wavelength, st.k2a, grid.orders, min_ppw, c["closure_from"], EDGE_KS)
    hset = HarmonicSet(COMM, st.operator, st.mesh.n, grid.orders, shifts, closed, free=free)
    return grid, shifts, hset


def _rhs(st, k, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(k, 2 * st.mesh.n)) + 1j * rng.normal(size=(k, 2 * st.mesh.n))


def _direct(st, order, shift):
    """H_k of an operator built apart from the set (no shared static rows), and S_k = H_k + shift I."""
    h = Operator(st.mesh, order * st.k2a, st.mat.nu).block(0, st.mesh.n)
    return h, h + shift * np.eye(len(h))


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_apply_equals_direct_solves_and_closure():
    st = _setting(K2A)
    grid, shifts, hset = _set(st)
    try:
        assert hset.resolved == RESOLVED and sorted(hset.closure) == list(range(3, HARMONICS))
        rhs = _rhs(st, HARMONICS)
        y, hy = hset.apply(rhs)
        assert y.shape == hy.shape == rhs.shape
        for j in RESOLVED:
            h, s = _direct(st, grid.orders[j], shifts[j])
            assert _rel(y[j], np.linalg.solve(s, rhs[j])) < SOLVE_TOL, j
            assert _rel(hy[j], h @ y[j]) < SOLVE_TOL, j
        for j in range(3, HARMONICS):      # H_k → Z I, Z = i k·k2a/2: y = B/(Z + shift), H y = Z y
            z = 0.5j * grid.orders[j] * K2A
            np.testing.assert_allclose(y[j], rhs[j] / (z + shifts[j]), rtol=CLOSURE_TOL, atol=0)
            np.testing.assert_allclose(hy[j], z * y[j], rtol=CLOSURE_TOL, atol=0)
    finally:
        hset.destroy()


def test_closing_is_the_set_with_more_harmonics_on_the_closure():
    """HarmonicSet.closing: the harmonics named go to the closure (as a set built with them closed has them),
    the others are solved by the shared factorisations (the same numbers as the set's), and destroying the
    view frees nothing the set holds."""
    st = _setting(K2A)
    grid, shifts, hset = _set(st)
    _, _, fewer = _set(st, min_ppw=15.0)                # k = 1, 3 resolved (57, 19 per wavelength)
    try:
        view = hset.closing([grid.orders[2]], st.operator, shifts)
        assert view.resolved == fewer.resolved == [0, 1] and sorted(view.closure) == sorted(fewer.closure)
        rhs = _rhs(st, HARMONICS, seed=3)
        (y, hy), (y_set, hy_set), (y_new, hy_new) = view.apply(rhs), hset.apply(rhs), fewer.apply(rhs)
        np.testing.assert_array_equal(y[:2], y_set[:2])
        np.testing.assert_array_equal(hy[:2], hy_set[:2])
        np.testing.assert_allclose(y[2:], y_new[2:], rtol=CLOSURE_TOL, atol=0)
        np.testing.assert_allclose(hy[2:], hy_new[2:], rtol=CLOSURE_TOL, atol=0)
        view.destroy()
        np.testing.assert_array_equal(hset.apply(rhs)[0], y_set)
    finally:
        hset.destroy()
        fewer.destroy()


def test_every_harmonic_unresolved_takes_the_closure():
    """min_ppw above every harmonic's resolution: nothing assembled, the closure for all."""
    st = _setting(K2A)
    grid, shifts, hset = _set(st, min_ppw=1e6)
    try:
        assert hset.resolved == [] and hset.systems == {} and sorted(hset.closure) == list(range(HARMONICS))
        rhs = _rhs(st, HARMONICS, seed=1)
        y, hy = hset.apply(rhs)
        z = 0.5j * np.asarray(grid.orders)[:, None] * K2A
        np.testing.assert_allclose(y, rhs / (z + shifts[:, None]), rtol=CLOSURE_TOL, atol=0)
        np.testing.assert_allclose(hy, z * y, rtol=CLOSURE_TOL, atol=0)
    finally:
        hset.destroy()


def test_static_harmonics_share_one_rows_block():
    """k2a = 0: every H_k is the static operator, assembled once: one numpy rows block (the same
    object) behind every harmonic, each with its own shift; at k2a > 0 each harmonic has its own."""
    st = _setting(0.0)
    grid, shifts, hset = _set(st)
    try:
        assert hset.resolved == list(range(HARMONICS))
        first = hset.systems[0].block
        assert all(hset.systems[j].block is first for j in hset.systems)
        h, _ = _direct(st, 1, 0.0)
        assert np.all(h.imag == 0)
        rhs = _rhs(st, HARMONICS, seed=2)
        y, _ = hset.apply(rhs)
        for j in range(HARMONICS):
            assert _rel(y[j], np.linalg.solve(h + shifts[j] * np.eye(len(h)), rhs[j])) < SOLVE_TOL, j
    finally:
        hset.destroy()
    grid, shifts, hset = _set(_setting(K2A))
    try:
        blocks = [hset.systems[j].block for j in hset.resolved]
        assert len({id(b) for b in blocks}) == len(blocks)
    finally:
        hset.destroy()


@pytest.mark.parametrize("shift_scale", [1.0, 0.0])
def test_solve_free_is_the_unshifted_solve(shift_scale):
    """solve_free: H_1⁻¹ rhs whatever the contact shift (its own factorisation when the shift is
    non-zero, the first harmonic's system when it is zero)."""
    st = _setting(K2A)
    grid, shifts, hset = _set(st, shift_scale=shift_scale, free=True)
    try:
        assert (hset.free_system is hset.systems[0]) == (shift_scale == 0.0)
        rhs = _rhs(st, 1, seed=3)[0]
        h, _ = _direct(st, 1, 0.0)
        assert _rel(hset.solve_free(rhs), np.linalg.solve(h, rhs)) < SOLVE_TOL
    finally:
        hset.destroy()


def test_solve_free_needs_the_first_harmonic_resolved():
    st = _setting(K2A)
    with pytest.raises(ValueError, match="first harmonic is not resolved"):
        _set(st, min_ppw=1e6, free=True)


@pytest.mark.parametrize("blocks", [False, True])
def test_closure_stack_is_each_closed_harmonic_solved_alone(blocks):
    """ClosureStack (all closed harmonics in four array products) against a 2×2 np.linalg.solve per point and
    harmonic (the edge blocks) or a division (the scalar plane-wave impedance); ImpedanceSystem is one harmonic of it."""
    rng = np.random.default_rng(5)
    points, shifts = 6, [0.3 + 0.1j, 0.7 - 0.2j, 1.1 + 0.0j]
    z = [rng.normal(size=(points, 2, 2)) + 1j * rng.normal(size=(points, 2, 2)) + 3 * np.eye(2) if blocks
         else 0.5j * k for k in (7, 9, 11)]
    systems = {j + 2: ImpedanceSystem(zj, s) for j, (zj, s) in enumerate(zip(z, shifts))}
    rhs = rng.normal(size=(3, 4, 2 * points)) + 1j * rng.normal(size=(3, 4, 2 * points))
    y, hy = ClosureStack(systems).apply(rhs)
    for n, (zj, s) in enumerate(zip(z, shifts)):
        b = rhs[n].reshape(4, points, 2)
        if blocks:
            want = np.linalg.solve((zj + s * np.eye(2))[None], b[..., None])[..., 0]
            h_want = np.einsum("pij,apj->api", zj, want)
        else:
            want, h_want = b / (zj + s), zj * b / (zj + s)
        assert np.max(np.abs(y[n] - want.reshape(4, -1))) < 1e-13
        assert np.max(np.abs(hy[n] - h_want.reshape(4, -1))) < 1e-13
        sys_ = systems[n + 2]
        assert np.max(np.abs(sys_.solve(rhs[n]) - y[n])) < 1e-15 and np.max(np.abs(sys_.multiply(y[n]) - hy[n])) < 1e-13
