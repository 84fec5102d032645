"""Helpers for tests that launch MPI jobs (``mpirun -n N python ...``).

* :func:`run_mpi` runs ``python -m bie_mpi ARGS`` under mpirun,
* :func:`run_python` runs an arbitrary script under mpirun the same way,
* :func:`has_scalar` tells whether a PETSc build with that scalar type is usable.

The environment of the job: OpenMPI may run as root and oversubscribe, one BLAS
thread per rank, ``BIE_MPI_SCALAR`` selects the Debian PETSc build (and a
``PETSC_DIR`` pointing at the Debian build of the *other* scalar type is
removed so it does not win).  On timeout the whole process group (mpirun and
every rank) is killed and :class:`subprocess.TimeoutExpired` is raised with the
output captured so far.
"""

from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import Mapping, Optional, Sequence

REPO_ROOT = Path(__file__).resolve().parent.parent
VENV_PYTHON = REPO_ROOT / ".venv" / "bin" / "python"
VENV_MPIRUN = REPO_ROOT / ".venv" / "bin" / "mpirun"
DEBIAN_PETSC_ROOT = "/usr/lib/petscdir"
SCALARS = ("complex", "real")

__all__ = [
    "REPO_ROOT",
    "python_executable",
    "mpirun_executable",
    "mpi_env",
    "run_mpi",
    "run_python",
    "run_command",
    "has_scalar",
    "has_mpirun",
]


def python_executable() -> str:
    """The repo's venv python if it exists, else the running interpreter."""
    return str(VENV_PYTHON) if VENV_PYTHON.exists() else sys.executable


def mpirun_executable() -> Optional[str]:
    """The setup.sh wrapper in .venv/bin if present, else ``mpirun`` on PATH."""
    if VENV_MPIRUN.exists() and os.access(VENV_MPIRUN, os.X_OK):
        return str(VENV_MPIRUN)
    return shutil.which("mpirun")


def has_mpirun() -> bool:
    return mpirun_executable() is not None


def _debian_scalar(petsc_dir: str) -> Optional[str]:
    real = os.path.realpath(petsc_dir)
    if not real.startswith(DEBIAN_PETSC_ROOT + os.sep):
        return None
    for s in SCALARS:
        if real.rstrip(os.sep).endswith("-" + s):
            return s
    return None


def mpi_env(scalar: str = "complex", extra_env: Optional[Mapping[str, str]] = None) -> dict:
    """Environment for an MPI job of the given scalar type."""
    if scalar not in SCALARS:
        raise ValueError(f"scalar must be one of {SCALARS}, got {scalar!r}")
    env = dict(os.environ)
    env.update(
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
        OPENBLAS_NUM_THREADS="1",
        OMP_NUM_THREADS="1",
        BIE_MPI_SCALAR=scalar,
        PYTHONUNBUFFERED="1",
    )
    petsc_dir = env.get("PETSC_DIR")
    if petsc_dir and _debian_scalar(petsc_dir) not in (None, scalar):
        del env["PETSC_DIR"]
    # Make `-m bie_mpi` work even without the editable install.
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(REPO_ROOT), env.get("PYTHONPATH", "")) if p
    )
    if extra_env:
        env.update(extra_env)
    return env


def run_command(
    cmd: Sequence[str],
    env: Optional[Mapping[str, str]] = None,
    timeout: float = 900,
    cwd=None,
    input: Optional[str] = None,
) -> subprocess.CompletedProcess:
    """Run ``cmd`` in its own process group (``input`` on its standard input, else none); capture text
    output; kill the group on timeout."""
    proc = subprocess.Popen(
        [str(c) for c in cmd],
        stdin=subprocess.DEVNULL if input is None else subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=None if env is None else dict(env),
        cwd=None if cwd is None else str(cwd),
        start_new_session=True,  # new process group: mpirun and all ranks
    )
    try:
        out, err = proc.communicate(input=input, timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        out, err = proc.communicate()
        raise subprocess.TimeoutExpired(proc.args, timeout, output=out, stderr=err) from None
    except BaseException:  # KeyboardInterrupt etc.: leave nothing behind
        _kill_group(proc)
        proc.communicate()
        raise
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _kill_group(proc: subprocess.Popen) -> None:
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            # mpirun gone; still sweep the group in case ranks linger.
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            return
        except subprocess.TimeoutExpired:
            continue


def _mpirun_cmd(nranks: int) -> list:
    mpirun = mpirun_executable()
    if mpirun is None:
        raise FileNotFoundError("mpirun not found: run `bash scripts/setup.sh`")
    if int(nranks) < 1:
        raise ValueError(f"nranks must be >= 1, got {nranks}")
    return [mpirun, "-n", str(int(nranks)), "--oversubscribe"]


def run_python(
    nranks: int,
    script_path,
    args: Sequence[str] = (),
    scalar: str = "complex",
    timeout: float = 900,
    cwd=None,
    extra_env: Optional[Mapping[str, str]] = None,
) -> subprocess.CompletedProcess:
    """``mpirun -n N --oversubscribe <python> SCRIPT ARGS`` with the MPI test environment."""
    cmd = _mpirun_cmd(nranks) + [python_executable(), str(script_path)] + [str(a) for a in args]
    return run_command(cmd, env=mpi_env(scalar, extra_env), timeout=timeout, cwd=cwd)


def run_mpi(
    nranks: int,
    args: Sequence[str],
    scalar: str = "complex",
    timeout: float = 900,
    cwd=None,
    extra_env: Optional[Mapping[str, str]] = None,
) -> subprocess.CompletedProcess:
    """``mpirun -n N --oversubscribe <python> -m bie_mpi ARGS`` with the MPI test environment."""
    if isinstance(args, (str, bytes, os.PathLike)):
        args = [args]
    cmd = _mpirun_cmd(nranks) + [python_executable(), "-m", "bie_mpi"] + [str(a) for a in args]
    return run_command(cmd, env=mpi_env(scalar, extra_env), timeout=timeout, cwd=cwd)


def run_script_or_skip(tmp_path, text: str, args: Sequence[str] = (), scalar: str = "complex",
                       nranks: int = 2, timeout: float = 180) -> subprocess.CompletedProcess:
    """Write `text` to tmp_path/script.py and run it under mpirun (run_python); the calling test is
    skipped where mpirun or a PETSc build of that scalar type is missing, and fails on a non-zero exit."""
    import pytest
    if not has_mpirun():
        pytest.skip("mpirun not found")
    if not has_scalar(scalar):
        pytest.skip(skip_reason(scalar))
    script = Path(tmp_path) / "script.py"
    script.write_text(text)
    res = run_python(nranks, script, args, scalar=scalar, timeout=timeout)
    assert res.returncode == 0, f"stdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    return res


_PROBE = (
    "import bie_mpi\n"
    "from petsc4py import PETSc\n"
    "import numpy\n"
    "print('complex' if numpy.iscomplexobj(PETSc.ScalarType(0)) else 'real')\n"
)


@functools.lru_cache(maxsize=None)
def has_scalar(scalar: str) -> bool:
    """True if a PETSc build with this scalar type is what ``BIE_MPI_SCALAR=scalar`` gets.

    Checked by importing petsc4py in a fresh (serial) interpreter with the same
    environment the MPI helpers use, so it is right for Debian builds and for
    cluster modules (whose fixed scalar type wins) alike.
    """
    if scalar not in SCALARS:
        raise ValueError(f"scalar must be one of {SCALARS}, got {scalar!r}")
    env = mpi_env(scalar)
    for var in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        env.pop(var, None)
    try:
        res = run_command([python_executable(), "-c", _PROBE], env=env, timeout=120, cwd=REPO_ROOT)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return res.returncode == 0 and res.stdout.strip().splitlines()[-1:] == [scalar]


def skip_reason(scalar: str) -> str:
    return (
        f"no usable {scalar} PETSc build (Debian: apt-get install python3-petsc4py-{scalar}; "
        "or a PETSc module with that scalar type)"
    )
