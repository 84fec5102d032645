"""Frictional contact: Fourier conventions, the projection, and the harmonic-balance loop against
the quasi-static Jenkins hysteresis, the friction law at every sample, limits and energy.

Small meshes (n_front = 64, quarter: 95 elements) and few harmonics keep this fast; the loop and
its checks do not depend on the mesh size.
"""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.config import build_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.app.drivers import contact as _contact  # noqa: E402

# Fourier round trips are exact up to rounding of sums over ~100 terms.
ROUND_TRIP = 1e-12
# The loop stops at max|y − q|/g < 1e-10 here, so the friction law holds to about this at every sample.
LOOP_TOL = 1e-10
LAW = 1e-7
# Quasi-static exactness (issue: 0.5 %); with the return mapping it is exact up to the loop tolerance.
QUASI_STATIC = 5e-3
COMM = MPI.COMM_SELF


# The element families the loop is checked on, with their test meshes (sqrt_quadratic: the default
# family, on a coarse mesh of its own with one ring, named, since with contact `auto` gives the contact band;
# its static solution is exact, so its checks are sharper; and on that mesh with its front ring split in
# two, the interior kept: the contact band, schema.CONTACT_BAND).
FAMILY_MESH = {"constant": {"element": "constant", "n_front": 64},
               "sqrt_quadratic": {"element": "sqrt_quadratic", "n_front": 40, "band_rings": 1, "front_ratio": 1.0},
               "sqrt_quadratic_split": {"element": "sqrt_quadratic", "n_front": 40, "band_rings": 2,
                                        "front_ratio": 0.5, "interior_ratio": 1.0}}


def make_case(k2a, g, harmonics=8, n_front=64, element="constant", **contact):
    """The penny at k2a pressed with q_n = 1 and kτ = g (silent loop stopping at LOOP_TOL)."""
    mesh = {**FAMILY_MESH[element], **({} if element != "constant" else {"n_front": n_front})}
    return build_case(1.0, k2a, g, mesh=mesh, contact={"harmonics": harmonics, "tol": LOOP_TOL, **contact})


def solve(st, g, orders=None):
    c = st.case["contact"]
    grid = friction.TimeGrid(odd_orders(c["harmonics"]) if orders is None else orders)
    hset = HarmonicSet(COMM, st.operator, st.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders))
    state = friction.solve(hset, grid, st.n, g, c, COMM, lambda m: None)
    hset.destroy()
    return grid, state


def jenkins(theta, g):
    """Net load n(θ)/τ of a Jenkins element under cos θ (reference README), for g < 1."""
    th = np.mod(theta, 2 * np.pi)
    back = np.arccos(1 - 2 * g)
    first = np.where(th < back, 1 - g, np.cos(th) + g)
    second = np.where(th - np.pi < back, -(1 - g), np.cos(th) - g)
    return np.where(th < np.pi, first, second)


def test_round_trip_and_no_aliasing():
    grid = friction.TimeGrid(odd_orders(8))
    rng = np.random.default_rng(1)
    c = rng.normal(size=(8, 5, 2)) + 1j * rng.normal(size=(8, 5, 2))
    f = grid.to_samples(c)
    assert f.shape == (32, 5, 2)
    assert np.max(np.abs(grid.to_harmonics(f) - c)) < ROUND_TRIP
    # odd harmonics are antiperiodic: f(θ + π) = −f(θ)
    assert np.max(np.abs(f[16:] + f[:16])) < ROUND_TRIP
    # the product of two such signals averages exactly over the samples (energy sums)
    g = grid.to_samples(c[::-1])
    exact = 0.5 * np.sum(np.real(c * np.conj(c[::-1])), axis=0)
    assert np.max(np.abs(np.mean(f * g, axis=0) - exact)) < ROUND_TRIP


@pytest.mark.parametrize("orders", [odd_orders(1), odd_orders(8), odd_orders(64), np.arange(1, 8)])
def test_fft_transforms_are_the_sums_they_stand_for(orders):
    """to_samples / to_harmonics (real FFTs) and the loop's half-period transforms equal the sums over
    e^{±ikθ_j} they replace; the whole period is the half and its negative (odd orders), or the loop works
    on every sample (even orders included)."""
    grid = friction.TimeGrid(orders)
    rng = np.random.default_rng(3)
    c = rng.normal(size=(len(orders), 7, 2)) + 1j * rng.normal(size=(len(orders), 7, 2))
    e = np.exp(1j * np.outer(grid.theta, grid.orders))
    f = np.tensordot(e, c, axes=1).real
    tol = ROUND_TRIP * np.max(np.abs(f))          # the sums over up to 256 terms round at ~1e-13 relative
    assert np.max(np.abs(grid.to_samples(c) - f)) < tol
    assert np.max(np.abs(grid.to_harmonics(f) - (2.0 / grid.nt) * np.tensordot(e.conj().T, f, axes=1))) < tol
    assert grid.half == (len(orders) != 7) and grid.ns == (grid.nt // 2 if grid.half else grid.nt)
    half = grid.loop_samples(c)
    assert half.shape == (grid.ns, 7, 2)
    assert np.max(np.abs(grid.full(half) - f)) < tol
    assert np.max(np.abs(grid.loop_harmonics(half) - c)) < tol


def test_time_grid_refuses_orders_at_or_above_nyquist():
    with pytest.raises(ValueError, match="orders must lie in 1..3"):
        friction.TimeGrid(np.array([1, 5]))


def test_rate_is_backward_difference():
    grid = friction.TimeGrid(odd_orders(4))
    c = np.array([1.0, 0.3j, -0.2, 0.1])
    f = grid.to_samples(c)
    dtheta = 2 * np.pi / grid.nt
    assert np.allclose(grid.to_samples(grid.rate * c), (f - np.roll(f, 1)) / dtheta, atol=ROUND_TRIP)


def test_peak_between_samples_and_on_plateaus():
    grid = friction.TimeGrid(odd_orders(8))
    smooth = np.cos(grid.theta - 0.05)[:, None]            # true peak 1 between two samples
    assert abs(grid.peak(smooth)[0] - 1) < 5e-5             # measured 1.1e-5; samples alone: 1.2e-3
    plateau = friction.np.clip(1.3 * np.cos(grid.theta), -1, 1)[:, None]
    assert grid.peak(plateau)[0] == 1.0                    # no overshoot at a stick plateau


def test_peak_keeps_a_plateau_whose_samples_differ_by_the_loop_tolerance():
    """The end of a stick plateau whose samples wiggle at 1e-6 (a loop at tol 1e-6) and then drop: the
    parabola through the last plateau sample would put the peak 1.6e-3 higher (seen at a/b = 2,
    k2a = 0.1, kτ = 0.3 before the second-neighbour test)."""
    grid = friction.TimeGrid(odd_orders(16))
    f = np.full(grid.nt, 0.5)
    f[10:17] = 0.700546 + 1e-6 * np.array([0.0, 0.02, 0.1, 0.6, 1.7, 0.0, 0.0])
    f[15:17] = 0.68753, 0.59279                                       # the drop after the plateau
    assert grid.peak(f[:, None])[0] == f.max()
    for phase in np.linspace(-0.45, 0.45, 10) * 2 * np.pi / grid.nt:   # smooth peaks between samples
        smooth = np.cos(grid.theta - phase)[:, None]
        assert abs(grid.peak(smooth)[0] - 1) < 5e-5


def test_project_disk():
    z = np.array([[3.0, 4.0], [0.1, 0.0], [0.0, 0.0]])
    q = friction.project_disk(z, 1.0)
    assert np.allclose(q, [[0.6, 0.8], [0.1, 0.0], [0.0, 0.0]])


@pytest.fixture(scope="module", params=[(k, f) for f in FAMILY_MESH for k in (0.0, 0.05)], ids=str)
def quasi_static(request):
    k2a, element = request.param
    st = Setting(make_case(k2a, 0.3, element=element))
    return st, {g: solve(st, g) for g in (0.3, 0.02, 1.2)}


def _k_ratio_samples(st, grid, state, static_k):
    k_hat = st.sif(state["du_hat"])
    return grid.to_samples(k_hat[0]) / static_k[None, :]


@pytest.mark.parametrize("g", [0.3, 0.02])
def test_quasi_static_jenkins(quasi_static, g):
    """k2a = 0 and 0.05: K(t)/K_static = n(t)/τ (Jenkins) and max|K|/K_static = 1 − g/τ, every station
    (exact at k2a = 0 up to the loop tolerance; at 0.05 inertia and radiation add O(k2a²))."""
    st, runs = quasi_static
    grid, state = runs[g]
    assert state["converged"] and state["stopped"] == "converged"
    # the mesh's own static SIF (no contact), so that the check is on the loop, not the mesh
    static_k = np.abs(st.sif(_static_solution(st))[0])
    ratio = _k_ratio_samples(st, grid, state, static_k)
    assert np.max(np.abs(ratio - jenkins(grid.theta, g)[:, None])) < QUASI_STATIC
    assert np.max(np.abs(grid.peak(ratio) - (1 - g))) < QUASI_STATIC * (1 - g)


def test_quasi_static_full_stick(quasi_static):
    """g ≥ τ: the faces never slip, K ≡ 0."""
    st, runs = quasi_static
    grid, state = runs[1.2]
    assert state["converged"]
    assert np.max(np.abs(state["du_hat"])) < 1e-12


def _static_solution(st):
    from bie_mpi.solvers.dense import DenseSystem
    op = st.operator(0)                                      # the static operator, whatever k2a
    sys_ = DenseSystem(COMM, st.n, 2, op.block, real_problem=True)
    sys_.factor()
    du = sys_.solve(op.load()).reshape(-1, 2)
    sys_.destroy()
    return du


@pytest.fixture(scope="module", params=list(FAMILY_MESH))
def dynamic(request):
    st = Setting(make_case(1.0, 0.3, element=request.param))
    return st, solve(st, 0.3)


def test_friction_law_at_every_sample(dynamic):
    """|q| ≤ g(1 + tol); stick (|q| < g) ⇒ v = 0; slip ⇒ v = −λ q, λ ≥ 0 — every element, every sample."""
    st, (grid, state) = dynamic
    g = 0.3
    assert state["converged"]
    q = state["y"]                                            # traction consistent with Δu (BIE)
    v = grid.to_samples(grid.rate[:, None, None] * state["du_hat"])
    qn = np.linalg.norm(q, axis=-1)
    vn = np.linalg.norm(v, axis=-1)
    v_scale = vn.max()
    assert qn.max() <= g * (1 + LAW)
    stick = qn < g * (1 - 1e-4)
    slip = vn > LAW * v_scale
    assert stick.any() and slip.any()
    assert np.max(vn[stick]) < LAW * v_scale
    cos = np.sum(q * v, axis=-1)[slip] / (qn[slip] * vn[slip])
    assert np.max(cos + 1) < LAW * 10                         # antiparallel where slipping
    assert np.max(np.abs(qn[slip] - g)) < g * LAW


def test_energy_balance(dynamic):
    """W_in = D + E_rad + E_num; D = g⟨|v|⟩ ≥ 0; E_rad ≥ 0 (radiation)."""
    st, (grid, state) = dynamic
    e = friction.energy_balance(grid, st.areas, state, 0.3)
    assert e["dissipation"] > 0 and e["radiated"] > 0
    total = e["dissipation"] + e["radiated"] + e["numerical"]
    assert abs(e["work_in"] - total) < 1e-7 * e["work_in"]
    assert abs(e["dissipation"] - e["g_abs_slip_rate"]) < 1e-6 * e["dissipation"]


def test_small_friction_gives_no_contact_and_friction_lowers_sif():
    st = Setting(make_case(1.0, 0.3))
    c = st.case["contact"]
    grid = friction.TimeGrid(odd_orders(c["harmonics"]))
    hset = HarmonicSet(COMM, st.operator, st.mesh.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders))
    peaks = []
    for g in (1e-5, 0.02, 0.3, 0.6):                         # one set of factorisations for all g
        state = friction.solve(hset, grid, st.mesh.n, g, c, COMM, lambda m: None)
        assert state["converged"]
        peaks.append(grid.peak(grid.to_samples(st.sif(state["du_hat"])[0])))
    hset.destroy()
    from bie_mpi.solvers.dense import DenseSystem
    op = st.operator(1)
    sys_ = DenseSystem(COMM, st.mesh.n, 2, op.block, real_problem=False)
    sys_.factor()
    free = np.abs(st.sif(sys_.solve(op.load()).reshape(-1, 2))[0])
    sys_.destroy()
    assert np.max(np.abs(peaks[0] / free - 1)) < 1e-4       # kτ → 0: the no-contact SIFs (effect ~ g)
    for lo, hi in zip(peaks[1:], peaks[:-1]):                # more friction, lower SIFs
        assert np.all(lo < hi)


def test_even_harmonics_vanish_when_included():
    """With k = 1, 2, …, 7 (even orders included) the iterates keep the even harmonics at zero:
    the load and the friction law are odd under θ → θ + π, and so is every step of the loop.
    (With even orders the sample space outnumbers the harmonics, so the loop is not run to
    convergence: the point is that even harmonics carry nothing and need not be solved for.)"""
    st = Setting(make_case(1.0, 0.3, harmonics=4, max_iter=30))
    grid, state = solve(st, 0.3, orders=np.arange(1, 8))
    amp = np.abs(state["du_hat"]).max(axis=(1, 2))
    assert amp[1::2].max() < 1e-12 * amp[0::2].max()


def test_not_converged_is_reported():
    st = Setting(make_case(1.0, 0.3, max_iter=3))
    groups, _ = _contact(st, COMM)
    attrs = groups["convergence"][1]
    assert attrs["converged"] is False or attrs["converged"] == np.False_
    assert attrs["iterations"] == 3 and attrs["stopped"] == "max_iter"


def test_start_from_a_fixed_point_stays_there():
    """solve_many(starts=…): a loop started from another loop's final z on the same problem is at its fixed
    point, so it stops at its first iterate with the same tractions (the error estimate starts its held loop
    from the finer mesh's own loop, a nearby problem)."""
    st = Setting(make_case(1.0, 0.3))
    c = st.case["contact"]
    grid = friction.TimeGrid(odd_orders(c["harmonics"]))
    hset = HarmonicSet(COMM, st.operator, st.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders))
    try:
        cold = friction.solve_many(hset, grid, st.n, [0.3], c, COMM, lambda m: None)[0]
        warm = friction.solve_many(hset, grid, st.n, [0.3], c, COMM, lambda m: None, starts=[cold["z"]])[0]
    finally:
        hset.destroy()
    assert cold["converged"] and cold["iterations"] > 5
    assert warm["converged"] and warm["iterations"] == 1
    assert np.max(np.abs(warm["q"] - cold["q"])) < 10 * LOOP_TOL * 0.3
