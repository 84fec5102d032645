"""bie_mpi.app.estimate: the error of a friction result from refining each knob is what it says it is.

The estimate's refined results (2K harmonics, the run's on the reused rows; then n_front × 4/3 on 2K, with its own closure
and with the run's) are compared with independent runs at those settings, and the written errors with the formulas of
app.estimate."""
import os

import numpy as np
import pytest
from mpi4py import MPI

import bie_mpi
from bie_mpi import config
from bie_mpi.app import estimate

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
FRICTION = os.path.join(ROOT, "cases", "penny_friction.yaml")
SMALL = {"mesh.element": "sqrt_quadratic", "mesh.n_front": 24, "mesh.band_rings": 1, "mesh.front_ratio": 1.0,
         "solver.sif_rows": 0, "load.k2a": 1.0, "contact.harmonics": 4}
# Reused rows against a fresh assembly of the same rows, the same LU and loop: measured 0 (bitwise).
SAME_TOL = 1e-12


def _run(**extra):
    return bie_mpi.solve(FRICTION, overrides={**SMALL, **extra}, comm=MPI.COMM_SELF)


def _held_run(est):
    """R on the estimate's finer mesh at 2K with the run's mesh's closed harmonics, built apart (its own assembly)."""
    from bie_mpi.app.setting import Setting
    from bie_mpi.solvers import friction
    from bie_mpi.solvers.harmonics import HarmonicSet
    run, fine = Setting(est.case), Setting(config.refined_case(est.case))
    c = fine.case["contact"]
    grid = friction.TimeGrid(friction.odd_orders(c["harmonics"]))
    held = run.closed_orders(grid.orders)
    assert held and held != fine.closed_orders(grid.orders)      # the finer mesh does assemble more here
    hset = HarmonicSet(MPI.COMM_SELF, fine.operator, fine.n, grid.orders, c["step"] * grid.rate, held)
    try:
        states = friction.solve_many(hset, grid, fine.n, [fine.g], c, MPI.COMM_SELF, lambda m: None)
        return estimate.peak(fine, grid, states[0], held)
    finally:
        hset.destroy()


@pytest.fixture(scope="module")
def runs():
    refined_n = config.refined_n_front(SMALL["mesh.n_front"])
    return (_run(**{"contact.error_estimate": "refine"}), _run(**{"contact.harmonics": 2 * SMALL["contact.harmonics"]}),
            _run(**{"mesh.n_front": refined_n, "contact.harmonics": 2 * SMALL["contact.harmonics"]}), _run())


def test_refined_results_equal_independent_runs(runs):
    est, double, fine, _ = runs
    a = est.groups["sif"][1]
    for i, name in enumerate(estimate.NAMES):
        assert abs(a[f"{name}_double_harmonics"] - double.peak_ratios[i]) < SAME_TOL
        assert abs(a[f"{name}_refined_mesh"] - fine.peak_ratios[i]) < SAME_TOL
    held = _held_run(est)              # the estimate starts this loop from the finer mesh's own: both stop at tol
    for i, name in enumerate(estimate.NAMES):
        assert abs(a[f"{name}_refined_mesh_run_closure"] - held[i]) < a[f"{name}_error_loop"]
    assert a["error_loops_converged"]
    assert a["error_estimate_version"] == config.ESTIMATE_VERSION


def test_errors_follow_the_formulas(runs):
    est = runs[0]
    a = est.groups["sif"][1]
    for i, name in enumerate(estimate.NAMES):
        r = est.peak_ratios[i]
        e_k = estimate.HARMONIC_FACTOR * abs(a[f"{name}_double_harmonics"] - r)
        held = a[f"{name}_refined_mesh_run_closure"]          # each step counted: no cancellation
        e_h = ((abs(held - a[f"{name}_double_harmonics"]) + abs(a[f"{name}_refined_mesh"] - held))
               / (1 - (3 / 4) ** estimate.MESH_RATE["sqrt_quadratic"]))
        assert np.isclose(a[f"{name}_error_harmonics"], e_k, rtol=1e-12, atol=0)
        assert np.isclose(a[f"{name}_error_mesh_closure"], e_h, rtol=1e-12, atol=0)
        e_tol = estimate.LOOP_FACTOR * est.case["contact"]["tol"] * r
        assert np.isclose(a[f"{name}_error_loop"], e_tol, rtol=1e-12, atol=0)
        assert np.isclose(a[f"{name}_error"], e_k + e_h + e_tol, rtol=1e-12, atol=0)
        assert a[f"{name}_error"] > 0


def test_no_estimate_by_default(runs):
    plain = runs[3]
    assert not any(k.endswith("_error") for k in plain.groups["sif"][1])


def test_refined_n_front_is_a_multiple_of_4():
    assert [config.refined_n_front(n) for n in (24, 72, 176, 256)] == [32, 96, 236, 344]
    assert config.refined_n_front(176, estimate.MESH_FACTOR ** 2) == 316
