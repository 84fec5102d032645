"""bie_mpi.runtime.environment under mpirun: both PETSc builds on two ranks with one BLAS thread, and
mpi_util's timeout ending the whole process group."""
import os
import subprocess
import textwrap

import pytest

from mpi_util import has_mpirun, run_python, run_script_or_skip

# ---------------------------------------------------------------- under mpirun

_HELLO = textwrap.dedent(
    """
    import os
    import bie_mpi
    from petsc4py import PETSc
    import numpy
    c = PETSc.COMM_WORLD
    PETSc.Sys.syncPrint(f"RANK {c.rank} {c.size} {numpy.dtype(PETSc.ScalarType).name} "
                        f"{os.environ.get('OPENBLAS_NUM_THREADS')}")
    PETSc.Sys.syncFlush()
    """
)


@pytest.mark.mpi
@pytest.mark.parametrize("scalar, dtype", [("complex", "complex128"), ("real", "float64")])
def test_two_rank_petsc_hello(tmp_path, scalar, dtype):
    res = run_script_or_skip(tmp_path, _HELLO, scalar=scalar)
    lines = sorted(l.split() for l in res.stdout.splitlines() if l.startswith("RANK "))
    assert lines == [["RANK", "0", "2", dtype, "1"], ["RANK", "1", "2", dtype, "1"]], res.stdout


@pytest.mark.mpi
def test_run_python_timeout_kills_process_group(tmp_path):
    if not has_mpirun():
        pytest.skip("mpirun not found")
    script = tmp_path / "sleep.py"
    pidfile = tmp_path / "pids"
    script.write_text(
        "import os, time\n"
        f"open({str(pidfile)!r}, 'a').write(f'{{os.getpid()}}\\n')\n"
        "time.sleep(600)\n"
    )
    with pytest.raises(subprocess.TimeoutExpired):
        run_python(2, script, timeout=8)
    import time
    pids = [int(p) for p in pidfile.read_text().split()] if pidfile.exists() else []
    assert len(pids) == 2, f"both ranks should have started within the timeout, got pids {pids}"
    deadline = time.time() + 10
    alive = pids
    while alive and time.time() < deadline:
        alive = [p for p in alive if _alive(p)]
        time.sleep(0.2)
    assert not alive, f"ranks still running after timeout: {alive}"


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purposes
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False
