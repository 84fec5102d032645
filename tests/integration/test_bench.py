"""bie_mpi.bench on tiny meshes: the driver starts its workers under mpirun (1 and 2 ranks, quarter and
full crack), fits growth exponents and writes the JSON the issue names. Figures are not judged here
(speed is measured by hand, not in tests); the structure, the flop accounting and the physics of what
the workers solved are."""
import importlib.util
import json

import pytest

from mpi_util import REPO_ROOT, has_scalar, mpi_env, mpirun_executable, python_executable, run_command, skip_reason

pytestmark = pytest.mark.skipif(not has_scalar("complex"), reason=skip_reason("complex"))

HEADLINE = ("gemm_gflops", "lu_gflops", "assembly_s", "factor_s", "iteration_s", "total_s", "n_unknowns", "ranks")
# The smallest meshes the 4-ring band of build_case's element (piecewise constants) allows, and a small zgemm
# ceiling: its 2048² products took 11 of each worker's 20 s here (the bench 3 min in all, 1.4 min with 256²).
SIZES, FULL, GEMM_N = "56,64,72,80", "56", "256"


def _machine():
    """benchmarks/machine.py (the code behind `python -m bie_mpi.bench`), loaded by file."""
    spec = importlib.util.spec_from_file_location("bench_machine", REPO_ROOT / "benchmarks" / "machine.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    env = mpi_env("complex", {"BIE_MPIRUN": mpirun_executable()})
    proc = run_command([python_executable(), "-m", "bie_mpi.bench", "--sizes", SIZES, "--ranks", "1,2",
                        "--full-sizes", FULL, "--gemm-n", GEMM_N, "--json", out], env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(out.read_text()), proc.stdout


def test_headline_keys(bench):
    res, stdout = bench
    for key in HEADLINE:
        assert key in res and res[key] > 0, key
    assert res["ranks"] == 2 and res["n_front"] == 80
    assert "headline (2 ranks" in stdout


def test_every_configuration_ran(bench):
    res, _ = bench
    got = {(r["ranks"], r["n_front"], r["symmetry"]) for r in res["runs"]}
    want = {(r, s, "quarter") for r in (1, 2) for s in (56, 64, 72, 80)} | {(2, 56, "full")}
    assert got == want


def test_flop_accounting(bench):
    """LU rate = (8/3) n³ / LU seconds for n complex unknowns, per harmonic too; the no-contact LU is
    the best of its NO_CONTACT_REPEATS samples."""
    NO_CONTACT_REPEATS = _machine().NO_CONTACT_REPEATS
    res, _ = bench
    for r in res["runs"]:
        nc = r["no_contact"]
        assert len(nc["lu_samples_s"]) == NO_CONTACT_REPEATS and nc["lu_s"] == min(nc["lu_samples_s"])
        assert nc["lu_gflops"] == pytest.approx(8 / 3 * r["n_unknowns"] ** 3 / nc["lu_s"] / 1e9, rel=1e-9)
        for h in r["contact"]["harmonics"]:
            assert h["unknowns"] == r["n_unknowns"]
            assert h["lu_gflops"] == pytest.approx(8 / 3 * h["unknowns"] ** 3 / h["lu_s"] / 1e9, rel=1e-9)


def test_fits_and_symmetry(bench):
    res, _ = bench
    assert set(res["fits"]) == {"1", "2"}
    for fit in res["fits"].values():
        assert set(fit) >= {"assembly", "lu", "iteration", "apply", "output"}
    (s,) = res["symmetry"]
    assert s["unknowns_full"] == 4 * s["unknowns_quarter"]
    # the LU of 4× the unknowns costs ~64× (measured 33× here); the assembly ratio on these tiny meshes is near
    # 1 (per-harmonic overheads; 0.99 seen in a CI run), so it is reported, not judged (figures are not judged here)
    assert s["lu_ratio"] > 1 and s["assembly_ratio"] > 0


def test_contact_loop_converged(bench):
    """The contact case each worker times is a real, converged projection loop (not a dry pass)."""
    res, _ = bench
    for r in res["runs"]:
        c = r["contact"]
        assert c["iterations"] > 1 and c["resolved"] == 2 and len(c["harmonics"]) == 2
