"""Reliability (issue 6) under mpirun: injected faults, a PETSc error, SIGTERM mid-run, the memory
refusal and the warnings (docs/reliability.md's second table; reliability_runs.py regenerates it).

Every MPI job has a timeout (mpi_util.run_mpi, or the explicit deadline of the SIGTERM test).
"""
import os
import time

import pytest

from mpi_util import REPO_ROOT, has_mpirun, run_mpi
from reliability_runs import (BAD_TIMEOUT, RANK_EXIT_GRACE, RUN_TIMEOUT, STOP_TIMEOUT, error_lines, proc_state,
                              run_small, sigterm_run)


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_exception_on_rank1_aborts_all(tmp_path):
    """BIE_MPI_FAULT_RANK=1 (test hook): rank 1 raises after PETSc init while rank 0 is in the run."""
    t0 = time.perf_counter()
    res, out = run_small(tmp_path, env={"BIE_MPI_FAULT_RANK": "1"}, timeout=BAD_TIMEOUT)
    assert time.perf_counter() - t0 < BAD_TIMEOUT
    assert res.returncode != 0
    lines = error_lines(res.stderr)
    fault = [ln for ln in lines if "error on rank 1: InjectedFault" in ln]
    assert len(fault) == 1, res.stderr
    # The only other line allowed: rank 0 reporting the SIGTERM with which MPI_Abort took it down.
    assert all("stopped by SIGTERM" in ln for ln in lines if ln not in fault), res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists() and not list(tmp_path.rglob("*.tmp-*"))


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_petsc_error_is_one_line(tmp_path):
    """A PETSc error (here: LU asked of MPIDense itself, which PETSc 3.18 lacks) is one line per rank."""
    res, out = run_small(tmp_path, extra=["-bie_mat_type", "dense"], timeout=BAD_TIMEOUT)
    assert res.returncode != 0
    lines = error_lines(res.stderr)
    assert lines and all("Error: error code" in ln and "does not support matrix type mpidense" in ln
                         for ln in lines if "error on rank" in ln), res.stderr
    assert not [ln for ln in res.stderr.splitlines() if ln.startswith("[0] ") or ln.startswith("[1] ")], res.stderr
    assert not out.exists()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_exception_in_input_check(tmp_path):
    """An unexpected exception inside rank 0's input check: one line, every rank exits, status 1."""
    res, out = run_small(tmp_path, env={"BIE_MPI_FAULT_RANK": "0", "BIE_MPI_FAULT_STAGE": "check"},
                      timeout=BAD_TIMEOUT)
    assert res.returncode == 1, res.stderr
    lines = error_lines(res.stderr)
    assert len(lines) == 1 and "internal error while checking the input: InjectedFault" in lines[0], res.stderr
    assert not out.exists()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_warnings_coarse_mesh_and_unused_petsc_option(tmp_path):
    """k2a = 40 on n_front 64 (1.4 elements per wavelength) warns and runs; -ksp_typo is reported unused."""
    res, out = run_small(tmp_path, extra=["--set", "load.k2a=40", "-ksp_typo", "gmres", "-bie_mat_type", "scalapack"])
    assert res.returncode == 0, res.stderr
    warn = [ln for ln in res.stderr.splitlines() if ln.startswith("bie_mpi: WARNING")]
    assert len(warn) == 2, res.stderr
    assert "mesh too coarse for load.k2a = 40: 1.43 elements per shear wavelength" in warn[0]
    assert "PETSc options not used" in warn[1] and "-ksp_typo gmres" in warn[1]
    assert "bie_mat_type" not in warn[1]  # queried by solve/dense.py: used
    assert "bie_mpi: memory: about" in res.stdout
    assert out.is_file()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_memory_refusal(tmp_path):
    """n_front 1024 (22 259 quarter elements, ~80 GB per rank) is refused before assembling, quickly."""
    from bie_mpi.app import memory
    avail = memory.available_bytes()
    if avail is None or avail > 150e9:
        pytest.skip("MemAvailable unknown or above the case's ~160 GB")
    t0 = time.perf_counter()
    res, out = run_small(tmp_path, extra=["--set", "mesh.n_front=1024"], timeout=BAD_TIMEOUT)
    took = time.perf_counter() - t0
    lines = error_lines(res.stderr)
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert "memory: the case needs about" in lines[0] and "--allow-memory" in lines[0] and "GB is available" in lines[0]
    assert "assembled" not in res.stdout
    assert took < 30, took
    assert not out.exists()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_sigterm_mid_run_then_rerun(tmp_path):
    """SIGTERM to mpirun's process group during assembly of a ~20–60 s run: it stops within 30 s,
    nothing under the final name, no temporary file; a re-run (small mesh) completes."""
    out = tmp_path / "result.h5"
    status, stopped, rest, err, ranks = sigterm_run(tmp_path)
    assert status != 0
    assert stopped < STOP_TIMEOUT
    assert "wrote" not in rest
    lines = error_lines(err)
    assert lines and all("stopped by SIGTERM" in ln for ln in lines), err
    assert "Traceback" not in err
    assert not out.exists()
    assert not list(tmp_path.rglob("*.tmp-*"))
    # every rank is gone: a rank other than 0 waits SIGNAL_GRACE s for rank 0 before it exits (app/cli.py),
    # so allow RANK_EXIT_GRACE seconds after mpirun has returned
    deadline = time.monotonic() + RANK_EXIT_GRACE
    alive = lambda pid: os.path.exists(f"/proc/{pid}") and proc_state(pid) not in ("Z", None)
    while any(alive(pid) for pid in ranks) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in ranks if alive(pid)]
    res = run_mpi(2, [str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"), "--set", "mesh.n_front=64",
                      "--set", f"output.path={out}"], timeout=RUN_TIMEOUT, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert out.is_file() and not list(tmp_path.rglob("*.tmp-*"))
