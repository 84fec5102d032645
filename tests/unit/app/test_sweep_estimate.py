"""bie_mpi.app.sweep.estimate: a task with contact.error_estimate: refine costs its own run, the refined
mesh's assembly and loops (the loops twice: its own closure and the run's), and the loops on 2K harmonics
with the assembly of those the run does not hold."""
import pytest

from bie_mpi.app.sweep import estimate as est
from bie_mpi.config import build_case, doubled_harmonics, refined_case

FRICTIONS = [None, 0.02, 0.3]


def test_refine_adds_the_refined_mesh_and_the_doubled_harmonics():
    plain = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64})
    refine = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64}, contact={"error_estimate": "refine"})
    terms = est.cost_terms(plain, FRICTIONS)
    fine = est.cost_terms(refined_case(plain), FRICTIONS[1:])
    double = est.cost_terms(doubled_harmonics(plain), FRICTIONS[1:])
    extra = (sum(est.RATES[k] * v for k, v in fine.items() if k != "start")
             + est.RATES["solve"] * fine["solve"] + est.RATES["element"] * fine["element"]
             + est.RATES["solve"] * double["solve"] + est.RATES["element"] * double["element"]
             + sum(est.RATES[k] * max(0.0, double[k] - terms[k]) for k in ("assembly_dynamic", "assembly_static")))
    assert est.task_seconds_of(refine, FRICTIONS) == pytest.approx(est.task_seconds_of(plain, FRICTIONS) + extra, rel=1e-12)
    assert extra > 0


def test_lift_adds_the_finer_mesh_systems():
    """contact.lift = 1 on the penny at k2a 5.6 (split n_front 64 closes k = 5; its finer mesh n_front 128): the
    lifted harmonic's assembly, LU and back-substitutions on its 2 n_F unknowns."""
    from bie_mpi.app.memory import lifted_unknowns
    plain = build_case(1.0, 5.6, 0.3, mesh={"element": "sqrt_quadratic"})
    lifted = build_case(1.0, 5.6, 0.3, mesh={"element": "sqrt_quadratic"}, contact={"lift": 1})
    n_lift, n_fine = lifted_unknowns(lifted)
    assert n_lift == 1 and n_fine == 4500 and lifted_unknowns(plain) == (0, 0)
    a, b = est.cost_terms(plain, FRICTIONS), est.cost_terms(lifted, FRICTIONS)
    share = 1.0                                      # k = 1, 3 assembled on the run's mesh: 2 groups of 1 rank
    assert b["lu"] == pytest.approx(8 / 3 * n_fine ** 3 * share) and a["lu"] == 0
    assert b["assembly_dynamic"] - a["assembly_dynamic"] == pytest.approx((n_fine / 2) ** 2 * share)
    assert b["solve"] - a["solve"] == pytest.approx(2 * est.ITERATIONS * n_fine ** 2 * share)
    assert est.task_seconds_of(lifted, FRICTIONS) > est.task_seconds_of(plain, FRICTIONS) + 15


def test_no_contact_task_ignores_the_key():
    case = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64}, contact={"error_estimate": "refine"})
    plain = build_case(1.0, 1.0, 0.02, mesh={"element": "constant", "n_front": 64})
    assert est.task_seconds_of(case, [None]) == est.task_seconds_of(plain, [None])


def test_the_runner_side_does_not_load_petsc():
    """The sweep runner launches `mpirun` for each task: it must not initialise MPI itself (a parent
    with MPI initialised passes its OpenMPI singleton environment on, and the task's mpirun exits 1 at
    once). Its estimate of a refine task goes through config.refined_case, not app.estimate."""
    import subprocess
    import sys
    code = ("import sys; from bie_mpi.app.sweep import runner, estimate; from bie_mpi import config; "
            "c = config.build_case(1.0, 1.0, 0.3, mesh={'element': 'constant', 'n_front': 64}, "
            "contact={'error_estimate': 'refine'}); estimate.estimate(c, [None, 0.3]); "
            "c = config.build_case(1.0, 5.6, 0.3, mesh={'element': 'sqrt_quadratic'}, contact={'lift': 1}); "
            "estimate.estimate(c, [None, 0.3]); "
            "print(sorted(m for m in ('petsc4py', 'mpi4py', 'petsc4py.PETSc', 'mpi4py.MPI') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout
