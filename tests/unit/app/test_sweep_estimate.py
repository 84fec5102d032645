"""bie_mpi.app.sweep.estimate: a task with contact.error_estimate: refine costs its own run, the refined
mesh's assembly and loops, and half its loops again (the K/2 harmonics on the reused rows)."""
import pytest

from bie_mpi.app.estimate import refined_case
from bie_mpi.app.sweep import estimate as est
from bie_mpi.config import build_case

FRICTIONS = [None, 0.02, 0.3]


def test_refine_adds_the_refined_mesh_and_half_the_loops():
    plain = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64})
    refine = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64}, contact={"error_estimate": "refine"})
    terms = est.cost_terms(plain, FRICTIONS)
    fine = est.cost_terms(refined_case(plain), FRICTIONS[1:])
    extra = sum(est.RATES[k] * v for k, v in fine.items() if k != "start") + 0.5 * (
        est.RATES["solve"] * terms["solve"] + est.RATES["element"] * terms["element"])
    assert est.task_seconds_of(refine, FRICTIONS) == pytest.approx(est.task_seconds_of(plain, FRICTIONS) + extra, rel=1e-12)
    assert extra > 0


def test_no_contact_task_ignores_the_key():
    case = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64}, contact={"error_estimate": "refine"})
    plain = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64})
    assert est.task_seconds_of(case, [None]) == est.task_seconds_of(plain, [None])
