"""bie_mpi.app.memory: the per-rank estimate against measured peaks and against its own model (units of
16 B (2N)²/p), the resolved harmonics against HarmonicSet's decision, and the one-line refusal."""
import bie_mpi  # noqa: F401  (first: picks the PETSc build)
import numpy as np
import petsc4py
import pytest
import yaml

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config as casemod  # noqa: E402
from bie_mpi.app import memory  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.bem import mesh as meshmod  # noqa: E402
from bie_mpi.config import build_case  # noqa: E402
from mpi_util import REPO_ROOT  # noqa: E402

# The estimate is a sum of a few exactly representable unit multiples: its pieces are compared to
# rounding of that sum (1e-12 relative), not to a measurement.
MODEL_TOL = 1e-12
KEYS = {"per_rank", "matrices", "unknowns", "harmonics", "harmonics_per_group", "ranks_per_group", "groups", "lifted",
        "lifted_unknowns"}
# A contact case whose resolved harmonics vary with k2a on a 23-element quarter (n_front 32, 2 rings):
# elements per wavelength of k = 1, 3, 5 at k2a = 0.5: 57, 19, 11.4 (min_ppw 10: three resolved).
SMALL_MESH = {"n_front": 32, "band_rings": 2}


def _unit(mesh, p):
    """One unit: this rank's rows of the 2N × 2N operator as complex numbers [B]."""
    return 16.0 * (2 * mesh.n) ** 2 / p


def _contact(k2a, **contact):
    return build_case(1.0, k2a, 0.3, mesh={"n_front": 64}, contact=contact)


def test_memory_estimate_matches_measured_peaks():
    """Measured peak RSS per rank (complex, 2 ranks, no contact, `/usr/bin/time` of the CLI run):
    0.447 GB (n_front 256), 1.348 GB (384), numba loaded by the dynamic remainder; the estimate must cover
    them, overstating by at most 25 %."""
    for n_front, measured in ((256, 0.447e9), (384, 1.348e9)):
        case = build_case(1.0, 1.0, mesh={"n_front": n_front})
        est = memory.estimate(case, meshmod.build(case), ranks=2)["per_rank"]
        assert measured <= est <= 1.25 * measured, (n_front, est)


def test_memory_estimate_matches_measured_peaks_of_the_default_family():
    """sqrt_quadratic (numba loaded), complex, 2 ranks, no contact, `/usr/bin/time -v` of the CLI run (the
    largest of 3–5 runs): 0.212 GB (cases/penny.yaml, k2a = 1: n_front auto 40), 0.239 GB
    (cases/ellipse_a2.yaml, k2a = 6: 72); covered, overstated by at most 25 %."""
    for name, k2a, measured in (("penny.yaml", 1.0, 0.212e9), ("ellipse_a2.yaml", 6.0, 0.239e9)):
        raw = yaml.safe_load((REPO_ROOT / "cases" / name).read_text())
        raw["load"]["k2a"] = k2a                   # before validation: n_front auto follows k2a
        case = casemod.validate(raw)
        est = memory.estimate(case, meshmod.build(case), ranks=2)["per_rank"]
        assert measured <= est <= 1.25 * measured, (name, case["mesh"]["n_front"], est)


def test_memory_estimate_covers_a_contact_run():
    """tests/cases/penny_friction_constant.yaml (n_front 128, 16 harmonics, complex), measured peak RSS per rank:
    0.322 GB on 1 rank, 0.277 GB on 2 (LU in place); covered, overstated by at most 30 %."""
    case = casemod.validate(yaml.safe_load((REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml").read_text()))
    for ranks, measured in ((1, 0.322e9), (2, 0.277e9)):
        est = memory.estimate(case, meshmod.build(case), ranks=ranks)["per_rank"]
        assert measured <= est <= 1.3 * measured, (ranks, est)


def test_memory_estimate_covers_the_default_family_contact_run():
    """cases/penny_friction.yaml (sqrt_quadratic 72, 15 of 64 harmonics assembled (harmonics auto at k2a 1),
    complex), `/usr/bin/time` of the CLI run: 1.065 GB peak per rank on 1 rank, 0.706 GB on 2 (24 December
    2026; with 16 harmonics 1.043 and 0.684 GB); covered, overstated by at most 25 %."""
    case = casemod.validate(yaml.safe_load((REPO_ROOT / "cases" / "penny_friction.yaml").read_text()))
    for ranks, measured in ((1, 1.065e9), (2, 0.706e9)):
        est = memory.estimate(case, meshmod.build(case), ranks=ranks)["per_rank"]
        assert measured <= est <= 1.25 * measured, (ranks, est)


def test_memory_contact_harmonics_and_refusal_text():
    case = _contact(1.0, harmonics=16, tol=1e-8, max_iter=10, step=1.0, min_ppw=10.0, anderson=5, report_every=1)
    mesh = meshmod.build(case)
    h = np.sqrt(mesh.areas.max())
    expect = sum(1 for k in range(1, 32, 2) if 2 * np.pi / (k * h) >= 10.0)
    assert memory.resolved_harmonics(case, mesh) == expect
    one = memory.estimate(case, mesh, ranks=1)
    two = memory.estimate(case, mesh, ranks=2)
    assert two["groups"] == min(2, expect) and two["per_rank"] < one["per_rank"]
    info, refusal, _ = memory.check(case, mesh, 2, 2, allow=False, available=1e6)
    assert refusal and "\n" not in refusal and "--allow-memory" in refusal
    assert memory.check(case, mesh, 2, 2, allow=True, available=1e6)[1] is None
    assert memory.check(case, mesh, 2, 2, allow=False, available=1e15)[1] is None


@pytest.mark.parametrize("ranks, units", [(1, 3.0), (2, 3.75), (4, 3.75)])
def test_estimate_structure_and_model_without_contact(ranks, units):
    """No contact, complex build: one harmonic, one group of every rank, and per rank BASE_WEIGHTED (k2a > 0:
    numba loaded for the dynamic remainder) + the rows
    block (1 unit), the matrix factorised in place (1), the temporaries (1) and ScaLAPACK's working
    memory on several ranks (¾)."""
    case = build_case(1.0, 1.0, mesh={"n_front": 64})
    mesh = meshmod.build(case)
    est = memory.estimate(case, mesh, ranks)
    assert set(est) == KEYS
    assert est["unknowns"] == 2 * mesh.n
    assert (est["harmonics"], est["harmonics_per_group"], est["groups"], est["ranks_per_group"]) == (1, 1, 1, ranks)
    assert est["per_rank"] == pytest.approx(memory.BASE_WEIGHTED + units * _unit(mesh, ranks), rel=MODEL_TOL)


@pytest.mark.parametrize("k2a, min_ppw", [(0.0, 10.0), (0.5, 10.0), (0.5, 4.0), (1.0, 10.0), (4.0, 10.0),
                                          (20.0, 10.0)])
def test_resolved_harmonics_as_the_harmonic_set_decides(k2a, min_ppw):
    """memory.resolved_harmonics counts what HarmonicSet assembles for the same case: the harmonics
    whose Operator.points_per_wavelength() ≥ contact.min_ppw (here from none to all 8)."""
    case = build_case(1.0, k2a, 0.3, mesh=SMALL_MESH, contact={"harmonics": 8, "min_ppw": min_ppw})
    st = Setting(case)
    c = case["contact"]
    by_operator = sum(st.operator(k).points_per_wavelength() >= min_ppw for k in range(1, 16, 2))
    grid, hset = st.contact_set(MPI.COMM_SELF)
    try:
        assert memory.resolved_harmonics(case, st.mesh) == len(hset.resolved) == by_operator
        assert len(hset.resolved) + len(hset.closure) == c["harmonics"]
    finally:
        hset.destroy()


def test_resolved_harmonics_span_none_to_all():
    """The cases above do cross the decision (a test of it, not of a constant)."""
    counts = {k2a: memory.resolved_harmonics(build_case(1.0, k2a, 0.3, mesh=SMALL_MESH, contact={"harmonics": 8}),
                                             meshmod.build(build_case(1.0, 0.0, mesh=SMALL_MESH)))
              for k2a in (0.0, 0.5, 1.0, 4.0)}
    assert counts == {0.0: 8, 0.5: 3, 1.0: 1, 4.0: 0}


def test_more_ranks_less_per_rank():
    """Per rank the estimate never grows with the ranks; it falls while ranks ≤ the resolved harmonics
    (each rank fewer harmonics) and, without contact, at every step (each rank fewer rows)."""
    case = _contact(1.0, harmonics=16)
    mesh = meshmod.build(case)
    k_res = memory.resolved_harmonics(case, mesh)
    assert k_res == 3
    per = [memory.estimate(case, mesh, r)["per_rank"] for r in range(1, 9)]
    assert all(b <= a for a, b in zip(per, per[1:])), per
    assert per[0] > per[1] > per[2], per
    free = build_case(1.0, 1.0, mesh={"n_front": 64})
    per = [memory.estimate(free, mesh, r)["per_rank"] for r in (1, 2, 3, 4, 8)]
    assert all(b < a for a, b in zip(per, per[1:])), per


@pytest.mark.parametrize("ranks", [1, 2])
def test_real_build_static_problem_uses_half_a_unit(ranks):
    """k2a = 0 without contact: the operator is real, so a real build holds the PETSc matrix in ½ unit
    where a complex build needs 1 (the rest is alike); at k2a > 0 a real build embeds the complex
    problem (x + iy ↦ (x, y)): 2 units."""
    static = build_case(1.0, 0.0, mesh={"n_front": 64})
    mesh = meshmod.build(static)
    unit = _unit(mesh, ranks)
    cplx = memory.estimate(static, mesh, ranks, complex_build=True)["per_rank"]
    real = memory.estimate(static, mesh, ranks, complex_build=False)["per_rank"]
    assert cplx - real == pytest.approx(0.5 * unit, rel=MODEL_TOL)
    dynamic = build_case(1.0, 1.0, mesh={"n_front": 64})
    cplx = memory.estimate(dynamic, mesh, ranks, complex_build=True)["per_rank"]
    real = memory.estimate(dynamic, mesh, ranks, complex_build=False)["per_rank"]
    assert real - cplx == pytest.approx(1.0 * unit, rel=MODEL_TOL)


def test_free_system_adds_a_unit_only_with_a_contact_shift():
    """free_system (a sweep task's no-contact curve beside its friction runs): H_1 factorised unshifted
    costs one more matrix (1 unit, complex build) when the contact shift step·λ_1 is non-zero; with no
    shift HarmonicSet reuses the first harmonic's system, and without contact there is nothing extra.
    Checked against what HarmonicSet builds for the same cases."""
    mesh = meshmod.build(build_case(1.0, 0.0, mesh=SMALL_MESH))
    shifted = build_case(1.0, 0.5, 0.3, mesh=SMALL_MESH, contact={"harmonics": 4})
    unshifted = build_case(1.0, 0.5, 0.3, mesh=SMALL_MESH, contact={"harmonics": 4})
    unshifted["contact"]["step"] = 0.0     # below the schema's range: the estimate's shift-free branch
    no_contact = build_case(1.0, 0.5, mesh=SMALL_MESH)
    extra = {name: memory.estimate(case, mesh, 1, free_system=True)["per_rank"]
             - memory.estimate(case, mesh, 1, free_system=False)["per_rank"]
             for name, case in (("shifted", shifted), ("unshifted", unshifted), ("no contact", no_contact))}
    assert extra["shifted"] == pytest.approx(_unit(mesh, 1), rel=MODEL_TOL)
    assert extra["unshifted"] == 0.0 and extra["no contact"] == 0.0
    for case, separate in ((shifted, True), (unshifted, False)):
        grid, hset = Setting(case).contact_set(MPI.COMM_SELF, free=True)
        try:
            assert (hset.free_system is not hset.systems[0]) == separate
        finally:
            hset.destroy()


def test_check_info_and_refusal_are_one_line():
    case = _contact(1.0, harmonics=16)
    mesh = meshmod.build(case)
    est = memory.estimate(case, mesh, 2)
    info, refusal, got = memory.check(case, mesh, 2, 2, allow=False, available=1e6)
    assert got == est
    assert "\n" not in info and info.startswith("memory: about ") and "GB available" in info
    assert "\n" not in refusal and refusal.startswith("memory: the case needs about ")
    assert "--allow-memory" in refusal and "(MemAvailable)" in refusal
    assert f"{est['unknowns']} complex unknowns per harmonic" in refusal
    # the node total is per rank × ranks on the node: refused for 2 ranks on the node, not for 1
    need_one = est["per_rank"]
    assert memory.check(case, mesh, 2, 1, allow=False, available=1.5 * need_one)[1] is None
    assert memory.check(case, mesh, 2, 2, allow=False, available=1.5 * need_one)[1] is not None


def test_error_estimate_counts_the_refined_mesh_and_the_doubled_harmonics():
    """contact.error_estimate: refine builds 2K harmonics from the run's rows while the run's are held, then
    assembles the harmonics of n_front × 4/3 after freeing both: the estimate is the larger peak."""
    from bie_mpi.config import refined_case
    for n_front in (64, 128):
        case = build_case(1.0, 1.0, 0.3, mesh={"n_front": n_front}, contact={"error_estimate": "refine"})
        plain = build_case(1.0, 1.0, 0.3, mesh={"n_front": n_front})
        fine = refined_case(plain)
        doubled = build_case(1.0, 1.0, 0.3, mesh={"n_front": n_front}, contact={"harmonics": 32})
        m = meshmod.build(plain)
        run = memory.estimate(plain, m, ranks=2)
        both = memory.estimate(doubled, m, ranks=2)["per_rank"] + run["matrices"]
        got = memory.estimate(case, meshmod.build(case), ranks=2)["per_rank"]
        assert got == max(both, memory.estimate(fine, meshmod.build(fine), ranks=2)["per_rank"])
        assert got > run["per_rank"]


def test_memory_estimate_covers_a_seed_sweep_task():
    """jobs/seed_figs.yaml tasks 1 (penny, k2a = 0.1: n_front 40, 16 harmonics assembled) and 10 (k2a = 1:
    n_front 64, 14 assembled), both on the contact band's split front ring, each with the unshifted H_1 of
    its no-contact curve, `/usr/bin/time` of `mpirun -n 2 python -m bie_mpi.sweep task` (25 December 2026,
    eighth stop): 0.291 and 0.675 GB peak per rank (one ring, 24 December: 0.252 and 0.739); covered,
    overstated by at most 30 % (task 1: 24 %, task 10: 19 %)."""
    from bie_mpi.app.sweep.estimate import estimate
    from bie_mpi.app.sweep.spec import FRICTION_KEY, check_spec, spec_case, tasks
    spec, base, _, _ = check_spec(str(REPO_ROOT / "jobs" / "seed_figs.yaml"))
    for task, measured in ((1, 0.291e9), (10, 0.675e9)):
        params = dict(tasks(spec)[task][1])
        mem = estimate(spec_case(spec, base, params, 0.02), spec[FRICTION_KEY])[0]
        assert measured <= mem <= 1.3 * measured, (task, mem)


def test_lifted_harmonic_adds_its_systems_and_covers_the_measured_peak():
    """contact.lift = 1 on the penny at k2a 3, n_front 40 (k = 7 closed; lifted to 96, 2676 unknowns): the estimate
    adds (LIFT_EXTRA + c) units of the lifted system and the transfers, and covers the measured one-rank peak
    (0.768 GB, `/usr/bin/time -v` of the CLI run, complex build) by at most 25 % more."""
    mk = lambda lift: build_case(1.0, 3.0, 0.3, mesh={"element": "sqrt_quadratic", "n_front": 40},
                                 contact={"harmonics": 4, "lift": lift})
    plain, lifted = mk(0), mk(1)
    mesh = meshmod.build(lifted)
    a, b = memory.estimate(plain, mesh, 1), memory.estimate(lifted, mesh, 1)
    n_f, n_c = b["lifted_unknowns"], b["unknowns"]
    assert (b["lifted"], n_f, a["lifted"]) == (1, 2676, 0)
    want = 16.0 * n_f ** 2 * (memory.LIFT_EXTRA + 1.0) + 8.0 * (n_f * n_c / 2 + (n_f / 2) ** 2)
    assert b["per_rank"] - a["per_rank"] == pytest.approx(want, rel=MODEL_TOL)
    assert 0.768e9 <= b["per_rank"] <= 1.25 * 0.768e9
