"""Frictional contact through the command line under MPI: the same answer on 1, 2 and 3 ranks
(3 ranks > the 2 resolved harmonics here: rows of one harmonic split over two ranks), real and
complex builds, the output layout, and a loop that stops short (exit 3, converged = false)."""
import os

import h5py
import numpy as np
import pytest

from mpi_util import REPO_ROOT, has_scalar, run_mpi

CASE = str(REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml")
# k2a = 1.5 on n_front 64: harmonics 1 and 3 are resolved (assembled), 5 and 7 take the closure.
SMALL = ["--set", "mesh.n_front=64", "--set", "contact.harmonics=4", "--set", "load.k2a=1.5",
         "--set", "contact.tol=1e-11", "--set", "contact.report_every=1000"]
# The bound between rank counts; LU on other layouts and the loop's 1e-11 stop give ~1e-10.
RANKS_TOL = 1e-8
TIMEOUT = 300
pytestmark = pytest.mark.mpi


def _run(tmp_path, n, name, extra=(), scalar="complex", expect=0):
    out = tmp_path / f"{name}.h5"
    res = run_mpi(n, [CASE, *SMALL, "--set", f"output.path={out}", *extra], scalar=scalar, timeout=TIMEOUT)
    assert res.returncode == expect, res.stderr[-2000:]
    return out, res


def _read(path):
    with h5py.File(path, "r") as f:
        return {k: f[k][()] for k in ("sif/KII_t", "sif/KIII_t", "time/slip", "time/traction", "sif/KII_over_static")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("friction_mpi")
    return tmp, _read(_run(tmp, 1, "n1")[0])


def _agree(a, b):
    for key in a:
        scale = np.nanmax(np.abs(a[key]))
        assert np.nanmax(np.abs(a[key] - b[key])) <= RANKS_TOL * scale, key


@pytest.mark.parametrize("n", [2, 3])
def test_ranks_agree(reference, n):
    tmp, ref = reference
    out, res = _run(tmp, n, f"n{n}")
    _agree(ref, _read(out))
    assert "impedance closure" in res.stdout


def test_real_build_agrees(reference):
    if not has_scalar("real"):
        pytest.skip("no real PETSc build on this machine")
    tmp, ref = reference
    _agree(ref, _read(_run(tmp, 2, "real", scalar="real")[0]))


def test_output_layout(reference):
    tmp, _ = reference
    with h5py.File(tmp / "n1.h5", "r") as f:
        nt, n = f["time/t"].shape[0], f["mesh/areas"].shape[0]
        assert nt == 16 and f["time/slip"].shape == (nt, n, 2) == f["time/traction"].shape
        m = f["sif/beta_deg"].shape[0]
        assert f["sif/KII_t"].shape == (nt, m) == f["sif/KIII_t"].shape
        c = f["convergence"].attrs
        assert bool(c["converged"]) and c["residual"] < 1e-11 and c["iterations"] == len(f["convergence/history"])
        g = f["solution"].attrs["g_over_tau"]
        assert np.max(np.linalg.norm(f["time/traction"][()], axis=-1)) <= g * (1 + 1e-9)
        e = f["energy"].attrs
        assert abs(e["work_in"] - e["dissipation"] - e["radiated"] - e["numerical"]) < 1e-8 * e["work_in"]


def test_not_converged_exit_and_file(tmp_path):
    out, res = _run(tmp_path, 2, "short", extra=["--set", "contact.max_iter=3"], expect=3)
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("bie_mpi")]  # mpirun adds its own notice
    assert len(lines) == 1 and lines[0].startswith("bie_mpi: error:") and "converged = false" in lines[0]
    assert "did not reach contact.tol = " in lines[0]
    assert "Traceback" not in res.stderr
    with h5py.File(out, "r") as f:
        assert not bool(f["convergence"].attrs["converged"]) and f["convergence"].attrs["iterations"] == 3
        assert f["convergence"].attrs["stopped"] == "max_iter"
    assert not [p for p in os.listdir(tmp_path) if ".tmp-" in p]
