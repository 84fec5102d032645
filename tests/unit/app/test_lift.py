"""contact.lift: the lowest closed orders assembled on a finer mesh (app.lift, solvers.lifted, Setting.lifts).

The wiring first: a harmonic "lifted" onto the run's own mesh with identity transfers gives the run's assembled
harmonic (the loop, du_fine and the SIFs read through the lift). Then a lifted run on the small penny (k2a 3,
n_front 24: k = 5 at 1.4 per wavelength is closed): the finer mesh resolves it, the file says so, the loop
converges and the friction law holds, and the lifted harmonic's K is the assembled one the edge closure stands
for (within the closure's measured 12-30 %). What the lift buys at the seed's settings: benchmarks/lifted_order.py.
"""
import os

import numpy as np
import pytest
from mpi4py import MPI

import bie_mpi
from bie_mpi import config
from bie_mpi.app import lift
from bie_mpi.app.setting import Setting
from bie_mpi.bem import transfer
from bie_mpi.config.schema import LIFT_PPW
from bie_mpi.solvers import friction
from bie_mpi.solvers.conditioning import reflection_radius
from bie_mpi.solvers.harmonics import HarmonicSet
from bie_mpi.solvers.lifted import Lift

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
FRICTION = os.path.join(ROOT, "cases", "penny_friction.yaml")
SMALL = {"mesh.element": "sqrt_quadratic", "mesh.n_front": 24, "mesh.band_rings": 1, "mesh.front_ratio": 1.0,
         "solver.sif_rows": 0, "load.k2a": 3.0, "contact.harmonics": 4, "contact.tol": 1e-8}
# The same systems through the lift's path (P = R = I) and DenseSystem's: rounding of two LUs of the same
# matrix assembled alike (measured ~1e-14); the loop's 1e-8 tolerance bounds how far it carries.
SAME_TOL = 1e-9
# The edge closure against assembled harmonics (tests/unit/bem/test_edge.py, EDGE_RATIO): |ratio| 0.87-1.15 measured.
EDGE_RATIO = (0.7, 1.35)


def _case(**extra):
    return config.load_case(FRICTION, config.override_items({**SMALL, **extra}))


def test_identity_lift_is_the_assembled_harmonic():
    st = Setting(_case(**{"load.k2a": 1.0}))
    c = st.case["contact"]
    grid = friction.TimeGrid(friction.odd_orders(c["harmonics"]))
    shifts = c["step"] * grid.rate
    closed = st.closed_orders(grid.orders)
    k = 3
    assert k not in closed
    eye = np.eye(st.n)
    plain = HarmonicSet(MPI.COMM_SELF, st.operator, st.n, grid.orders, shifts, closed)
    lifted = HarmonicSet(MPI.COMM_SELF, st.operator, st.n, grid.orders, shifts, closed,
                         lift={k: Lift(st.operator(k), st.n, eye, eye)})
    try:
        a, b = (friction.solve_many(h, grid, st.n, [st.g], c, MPI.COMM_SELF, lambda m: None)[0] for h in (plain, lifted))
    finally:
        plain.destroy()
        lifted.destroy()
    assert "du_fine" not in a and set(b["du_fine"]) == {k}
    scale = np.max(np.abs(a["du_hat"]))
    assert np.max(np.abs(b["du_hat"] - a["du_hat"])) < SAME_TOL * scale
    assert np.max(np.abs(b["du_fine"][k].reshape(-1, 2) - a["du_hat"][1])) < SAME_TOL * scale
    st.fine = st                                         # the "finer" mesh is the run's own: its stations
    got, want = st.sif(b["du_hat"], grid.orders, fine=b["du_fine"]), st.sif(a["du_hat"], grid.orders)
    for g, w in zip(got, want):
        assert np.max(np.abs(g - w)) < SAME_TOL * np.max(np.abs(w))


@pytest.fixture(scope="module")
def runs():
    """(lifted, plain) runs of the small penny at k2a 3 (k = 5 closed on its mesh)."""
    return tuple(bie_mpi.solve(FRICTION, overrides={**SMALL, **extra}, comm=MPI.COMM_SELF)
                 for extra in ({"contact.lift": 1}, {}))


def test_lifted_run_records_what_it_lifted(runs):
    lifted, plain = runs
    st = Setting(lifted.case)
    attrs = lifted.groups["solution"][1]
    assert list(attrs["lifted_orders"]) == [5] and st.lifted_orders(friction.odd_orders(4)) == [5]
    assert list(plain.groups["solution"][1]["lifted_orders"]) == [] and plain.groups["solution"][1]["lift_n_front"] == 0
    n_fine = attrs["lift_n_front"]
    fine = Setting({**lifted.case, "mesh": {**lifted.case["mesh"], "n_front": n_fine}})
    assert fine.mesh.points_per_wavelength(5 * 3.0) >= LIFT_PPW            # the finer mesh resolves k = 5
    coarser = Setting({**lifted.case, "mesh": {**lifted.case["mesh"], "n_front": n_fine - 4}})
    assert coarser.mesh.points_per_wavelength(5 * 3.0) < LIFT_PPW          # and is the coarsest that does
    assert st.mesh.points_per_wavelength(5 * 3.0) < lifted.case["contact"]["min_ppw"]   # the run's would close it


def test_lifted_run_converges_and_keeps_the_law(runs):
    lifted, _ = runs
    conv = lifted.groups["convergence"][1]
    assert conv["converged"] and conv["stopped"] == "converged"
    q = lifted.groups["time"][0]["traction"] / lifted.case["load"]["tau"]
    g = config.friction_strength(lifted.case)
    assert np.max(np.linalg.norm(q, axis=-1)) <= g * (1 + 1e-12)        # |q| <= g at every point and sample


def test_lifted_harmonic_is_what_the_closure_stands_for(runs):
    lifted, plain = runs
    j = list(lifted.groups["sif"][0]["orders"]).index(5)
    for name in ("KII_hat", "KIII_hat"):
        got, closure = lifted.groups["sif"][0][name][j], plain.groups["sif"][0][name][j]
        big = np.abs(closure) > 0.5 * np.max(np.abs(closure))
        ratio = np.abs(closure[big]) / np.abs(got[big])
        assert EDGE_RATIO[0] < ratio.min() and ratio.max() < EDGE_RATIO[1], (name, ratio.min(), ratio.max())
        assert np.max(np.abs(got - closure)) > 1e-3 * np.max(np.abs(closure))     # and it is not the closure's


def test_the_lifted_step_expands_no_more_than_the_assembled_ones():
    """The loop's linear step of every harmonic, as the spectral radius of its Douglas–Rachford reflection
    (solvers.conditioning.reflection_radius): on the small penny at k2a 1 (16 harmonics, k = 13 lifted to n_front 56)
    the lifted order's, with F's slip fitted by C's slip space (bem.transfer.slip_fit_matrix), stays within the
    assembled orders' (measured 0.72 against 0.77-1.04), where F's slip sampled at C's points reaches 1.07: the
    expansion that slowed and stalled the loop (docs/performance.md, "Lifted harmonics")."""
    st = Setting(_case(**{"load.k2a": 1.0, "contact.harmonics": 16, "contact.lift": 1}))
    c = st.case["contact"]
    grid = friction.TimeGrid(friction.odd_orders(c["harmonics"]))
    lifts, closed = st.lifts(grid.orders), st.closed_orders(grid.orders)
    assert list(lifts) == [13]
    shift = dict(zip(grid.orders, c["step"] * grid.rate))
    assembled = max(reflection_radius(np.linalg.inv(st.operator(k).block(0, st.n)), shift[k])
                    for k in grid.orders if k not in closed and k not in lifts)
    fit = reflection_radius(lift.dense_map(lifts[13]), shift[13])
    sampled = reflection_radius(lift.dense_map(lifts[13], transfer.slip_matrix(st.points, st.fine.mesh, st.fine.basis)),
                                shift[13])
    assert fit <= assembled < sampled, (fit, assembled, sampled)


def test_piecewise_constants_refuse_lift():
    with pytest.raises(config.CaseError, match="contact.lift = 1: only for mesh.element"):
        _case(**{"mesh.element": "constant", "mesh.band_rings": 4, "solver.sif_rows": 2, "contact.lift": 1})


def test_a_finer_mesh_beyond_the_largest_is_refused_at_validation(monkeypatch):
    """The small penny at k2a 3 lifts k = 5 to n_front 68 (above); with the largest mesh n_front 64
    (config.schema.MAX_N_FRONT lowered from 4096 for the test) that is a one-line CaseError at validation, before
    anything is assembled."""
    import sys
    assert config.lifted_orders(_case(**{"contact.lift": 1})) == [5]
    monkeypatch.setattr(sys.modules["bie_mpi.config.validate"], "MAX_N_FRONT", 64)   # the module, not config.validate()
    with pytest.raises(config.CaseError, match=r"^contact.lift = 1: harmonic k = 5 at k2a 3 needs n_front > 64 for "):
        _case(**{"contact.lift": 1})


def test_more_lifted_orders_than_measured_are_refused():
    """contact.lift beyond config.schema.LIFT_MAX (4, the most measured): refused with the allowed range."""
    with pytest.raises(config.CaseError, match=r"^contact.lift = 5: must be .*0\.\.4$"):
        _case(**{"contact.lift": 5})


def test_two_lifted_orders_converge_like_one(runs):
    """The small penny with k = 5 and 7 lifted (n_front 96): the loop converges in about the one-lifted run's
    iterations (measured 48 against 66, and 71 unlifted; the slip fitted, bem.transfer.slip_fit_matrix) and keeps
    |q| ≤ g."""
    one, _ = runs
    two = bie_mpi.solve(FRICTION, overrides={**SMALL, "contact.lift": 2}, comm=MPI.COMM_SELF)
    attrs, conv = two.groups["solution"][1], two.groups["convergence"][1]
    assert list(attrs["lifted_orders"]) == [5, 7]
    assert conv["converged"] and conv["iterations"] <= 1.5 * one.groups["convergence"][1]["iterations"]
    q = two.groups["time"][0]["traction"] / two.case["load"]["tau"]
    assert np.max(np.linalg.norm(q, axis=-1)) <= config.friction_strength(two.case) * (1 + 1e-12)
