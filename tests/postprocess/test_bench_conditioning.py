"""Conditioning of the operator and GMRES instead of LU, in process on one rank
(the functions of benchmarks/conditioning.py, so the benchmark is what is tested)."""
import importlib.util

import pytest

from mpi_util import REPO_ROOT

_PATH = REPO_ROOT / "benchmarks" / "conditioning.py"
_spec = importlib.util.spec_from_file_location("bench_conditioning", _PATH)
cond = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cond)  # imports bie_mpi before numpy's BLAS / petsc4py are set up

# cond1_rows is a lower bound "within a factor of a few" (solvers.conditioning.cond1_rows); the project's
# own check of that claim (tests/unit/solvers/test_conditioning.py, random matrices) allows a factor of 10.
ESTIMATE_FACTOR = 10.0
# The estimate may not exceed the exact value (it is a lower bound) beyond rounding.
LOWER_BOUND_SLACK = 1e-9
# Fitted p in cond1 ∝ (1/h)^p: the hypersingular operator has order 1 (σ_max ~ 1/h, σ_min fixed
# by the crack size), so p = 1; the bounds lie halfway to an order-0 (p = 0) and order-2 (p = 2) operator.
EXPONENT_BOUNDS = (0.5, 1.5)
# GMRES stops at relative residual RTOL = 1e-10; with cond1 ~ 1e2 on these meshes the error of Δu
# is at most ~1e-8 relative; 10× margin for the SIF read from the rows nearest the front.
SIF_TOL = 1e-7
PENNY, ELLIPSE = 1.0, 0.5
SMALL_MESHES = (56, 96, 128)       # penny n_front; 56 is the smallest the 4-ring band allows
ELLIPSE_MESH = 176                 # the smallest a/b = 2 mesh with 4 band rings
GMRES_SETTING = (30, "none")       # PETSc's default restart, no preconditioner


def _estimate_and_exact(aspect, n_front, k2a):
    st, op, block = cond.assemble(aspect, n_front, k2a)
    return cond.lu(st, op, block, k2a)[0], cond.cond1_exact(block)


@pytest.mark.parametrize("k2a", [0.0, 1.0])
def test_cond1_rows_within_factor_penny(k2a):
    est, exact = _estimate_and_exact(PENNY, 64, k2a)
    assert exact / ESTIMATE_FACTOR <= est <= exact * (1 + LOWER_BOUND_SLACK), (est, exact)


def test_cond1_rows_within_factor_ellipse():
    """Failed (0.033 × exact) before cond1_rows had smooth probes: the few small elements set ‖H‖₁ and
    ±1 probes missed the large action of H⁻¹ on smooth slips; measured 0.25 × exact with them."""
    est, exact = _estimate_and_exact(ELLIPSE, ELLIPSE_MESH, 1.0)
    assert exact / ESTIMATE_FACTOR <= est <= exact * (1 + LOWER_BOUND_SLACK), (est, exact)


def test_condition_grows_like_one_over_h():
    rows = [{"n_front": nf, "cond1_exact": cond.cond1_exact(cond.assemble(PENNY, nf, 1.0)[2])}
            for nf in SMALL_MESHES]
    p = cond.fit(rows, lambda r: r["n_front"])
    assert EXPONENT_BOUNDS[0] <= p <= EXPONENT_BOUNDS[1], (p, rows)


def test_gmres_reproduces_lu_and_slows_under_refinement():
    from petsc4py import PETSc
    iterations = []
    for nf in (64, 128):
        st, op, block = cond.assemble(PENNY, nf, 1.0)
        ref = cond.lu(st, op, block, 1.0)[1]
        g = cond.gmres(st, block, 1.0, op.load(1.0), ref, *GMRES_SETTING)
        assert g["converged"] and g["ksp"] == "gmres", g
        assert g["sif_err"] <= SIF_TOL, g
        iterations.append(g["iterations"])
    assert iterations[1] > iterations[0], iterations
    assert not PETSc.Options().hasName("ksp_type")  # the options were removed again
