"""bie_mpi.runtime.environment.prepare(): PETSc build choice and BLAS threads, checked in subprocesses
(the scalar type cannot change inside a process once petsc4py is imported). Under mpirun:
tests/integration/test_environment_mpi.py."""

import json
import os
import subprocess
import textwrap

import pytest

from mpi_util import REPO_ROOT, python_executable

_SCRUB = (
    "PETSC_DIR", "PETSC_ARCH", "BIE_MPI_SCALAR", "OMPI_COMM_WORLD_SIZE", "PMI_SIZE",
    "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
)

_REPORT = textwrap.dedent(
    """
    import json, os, sys
    import bie_mpi
    numpy_before = "numpy" in sys.modules
    petsc_before = "petsc4py" in sys.modules
    out = {
        "numpy_before": numpy_before,
        "petsc_before": petsc_before,
        "PETSC_DIR": os.environ.get("PETSC_DIR"),
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
        "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
        "version": bie_mpi.__version__,
    }
    if os.environ.get("WANT_PETSC") == "1":
        from petsc4py import PETSc
        import numpy
        out["scalar"] = numpy.dtype(PETSc.ScalarType).name
    print("REPORT " + json.dumps(out))
    """
)


def _run(env_overrides=None, want_petsc=True):
    env = {k: v for k, v in os.environ.items() if k not in _SCRUB}
    env["WANT_PETSC"] = "1" if want_petsc else "0"
    env.update(env_overrides or {})
    res = subprocess.run(
        [python_executable(), "-c", _REPORT], env=env, cwd=str(REPO_ROOT),
        capture_output=True, text=True, timeout=120,
    )
    return res


def _report(res):
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    line = [l for l in res.stdout.splitlines() if l.startswith("REPORT ")][-1]
    return json.loads(line[len("REPORT "):])


def _debian_dir(scalar):
    from bie_mpi.runtime.environment import debian_petsc_dir  # pure stdlib, safe to import here
    return debian_petsc_dir(scalar)


# ---------------------------------------------------------------- PETSc choice

@pytest.mark.parametrize(
    "scalar_env, expected",
    [(None, "complex128"), ("complex", "complex128"), ("real", "float64"), (" Real ", "float64")],
)
def test_scalar_choice(scalar_env, expected):
    want = "real" if expected == "float64" else "complex"
    if _debian_dir(want) is None:
        pytest.skip(f"no Debian {want} PETSc build under /usr/lib/petscdir")
    env = {} if scalar_env is None else {"BIE_MPI_SCALAR": scalar_env}
    rep = _report(_run(env))
    assert rep["scalar"] == expected
    assert rep["PETSC_DIR"] == _debian_dir(want)
    assert rep["version"] == "0.1.0"


def test_prepare_runs_before_numpy_and_petsc4py():
    rep = _report(_run(want_petsc=False))
    assert rep["numpy_before"] is False, "import bie_mpi must not import numpy (threads must be set first)"
    assert rep["petsc_before"] is False, "import bie_mpi must not import petsc4py (PETSC_DIR must be set first)"


def test_invalid_scalar_is_an_error():
    res = _run({"BIE_MPI_SCALAR": "quaternion"}, want_petsc=False)
    assert res.returncode != 0
    assert "BIE_MPI_SCALAR" in res.stderr and "complex" in res.stderr


def test_existing_petsc_dir_is_left_alone():
    """A PETSC_DIR already set (cluster module, or the user's choice) wins over BIE_MPI_SCALAR."""
    real_dir = _debian_dir("real")
    if real_dir is None:
        pytest.skip("no Debian real PETSc build to point PETSC_DIR at")
    # Set PETSC_DIR before the interpreter starts, as a module would; Debian's .pth then finds it.
    res = _run({"PETSC_DIR": real_dir, "BIE_MPI_SCALAR": "complex"})
    rep = _report(res)
    assert rep["PETSC_DIR"] == real_dir
    assert rep["scalar"] == "float64"
    assert "PETSC_DIR wins" in res.stderr  # the conflict is reported, not silently ignored


def test_prepare_is_idempotent_in_process():
    code = textwrap.dedent(
        """
        import os, sys
        import bie_mpi
        from bie_mpi.runtime import environment
        first = os.environ.get("PETSC_DIR")
        n = len(sys.path)
        environment.prepare()
        environment.prepare()
        assert os.environ.get("PETSC_DIR") == first, (first, os.environ.get("PETSC_DIR"))
        print("OK", len(sys.path) - n)
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in _SCRUB}
    res = subprocess.run([python_executable(), "-c", code], env=env, cwd=str(REPO_ROOT),
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split()[-2:] == ["OK", "0"]


def test_debian_dir_glob_prefers_newest(tmp_path):
    from bie_mpi.runtime.environment import debian_petsc_dir
    for ver in ("petsc3.18", "petsc3.9", "petsc3.21", "petsc64-3.30"):
        for s in ("complex", "real"):
            (tmp_path / ver / f"x86_64-linux-gnu-{s}" / "lib/python3/dist-packages/petsc4py").mkdir(parents=True)
    assert debian_petsc_dir("complex", root=str(tmp_path)).endswith("petsc3.21/x86_64-linux-gnu-complex")
    assert debian_petsc_dir("real", root=str(tmp_path)).endswith("petsc3.21/x86_64-linux-gnu-real")
    assert debian_petsc_dir("real", root=str(tmp_path / "nothing")) is None


# ---------------------------------------------------------------- threads

@pytest.mark.parametrize("var", ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"])
def test_threads_pinned_under_multirank_mpi(var):
    rep = _report(_run({var: "2"}, want_petsc=False))
    assert rep["OPENBLAS_NUM_THREADS"] == "1"
    assert rep["OMP_NUM_THREADS"] == "1"


def test_threads_user_value_kept():
    rep = _report(_run({"OMPI_COMM_WORLD_SIZE": "4", "OPENBLAS_NUM_THREADS": "3"}, want_petsc=False))
    assert rep["OPENBLAS_NUM_THREADS"] == "3"
    assert rep["OMP_NUM_THREADS"] == "1"


@pytest.mark.parametrize("size", [None, "1"])
def test_threads_untouched_serial(size):
    env = {} if size is None else {"OMPI_COMM_WORLD_SIZE": size}
    rep = _report(_run(env, want_petsc=False))
    assert rep["OPENBLAS_NUM_THREADS"] is None
    assert rep["OMP_NUM_THREADS"] is None


# ---------------------------------------------------------------- malloc

_FAULTS = textwrap.dedent(
    """
    import json, resource
    import bie_mpi
    from bie_mpi.runtime import environment
    import numpy as np
    x = [np.ones(500_000) for _ in range(3)]  # 4 MB each: loop temporaries at 64 harmonics
    del x
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        a, b = np.ones(500_000), np.ones(500_000)
        del a, b
    print("REPORT " + json.dumps({"faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before,
                                  "malloc": environment.STATE.get("malloc")}))
    """
)


def _faults(env_overrides):
    env = {k: v for k, v in os.environ.items() if k not in _SCRUB + ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")}
    env.update(env_overrides)
    res = subprocess.run([python_executable(), "-c", _FAULTS], env=env, cwd=str(REPO_ROOT),
                         capture_output=True, text=True, timeout=120)
    return _report(res)


def test_loop_temporaries_reuse_the_heap():
    """After `import bie_mpi` freed 4 MB arrays' pages serve the next ones (no fresh zero-filled pages: < 1 fault per
    allocation, where each of an array's 977 pages faults when mapped anew: glibc's defaults gave 96 083 faults for
    these 100 allocations, trimming the heap at every free); a user's MALLOC_MMAP_THRESHOLD_ is kept (at 128 kB every
    allocation maps and faults again)."""
    tuned = _faults({})
    assert tuned["malloc"].startswith("mmap threshold 16 MB") and tuned["faults"] < 50, tuned
    user = _faults({"MALLOC_MMAP_THRESHOLD_": "131072"})
    assert user["malloc"] == "left alone" and user["faults"] > 100 * 900, user
