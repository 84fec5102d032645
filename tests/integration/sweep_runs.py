"""What the sweep tests share (tests/integration): a tiny 4-task spec, the `python -m bie_mpi.sweep`
command with its environment, and the task files of a sweep folder."""
import pytest
import yaml

from mpi_util import REPO_ROOT, has_scalar, mpi_env, mpirun_executable, python_executable, run_command, skip_reason

# Every sweep test needs the complex build (tasks run `python -m bie_mpi` under mpirun).
needs_complex = pytest.mark.skipif(not has_scalar("complex"), reason=skip_reason("complex"))

PENNY = REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"
FIGS = REPO_ROOT / "postprocess" / "figs3to6.py"
# A 4-task sweep (a/b = 1, 2; k2a = 0, 1; no contact, k_tau = 0.02, 0.3 at q_n = 1 Pa) on small meshes
# with 4 odd harmonics: ~3-6 s per task on one rank, ~15 s for the whole sweep here.
TINY = {
    "base": str(PENNY),
    "vary": {"crack.b": [1.0, 0.5], "load.k2a": [0.0, 1.0], "mesh.n_front": [96], "mesh.band_rings": [2],
             "solver.sif_rows": [2], "contact.harmonics": [4]},
    "friction": [None, 0.02, 0.3],
    "contact": {"normal_pressure": 1.0},
    "output": "out",
}
N_TASKS = 4
# The task files are named by the values of the keys varied over more than one value (in spec order,
# floats by repr), task ids in the order of the product of `vary`.
TASK_NAMES = [f"task_crack.b={b!r}_load.k2a={k!r}" for b in (1.0, 0.5) for k in (0.0, 1.0)]
CMD_TIMEOUT = 120          # list / merge / figures: seconds at most
SWEEP_TIMEOUT = 300        # a whole local sweep (~15 s here)


def run_sweep(*args, cwd=REPO_ROOT, timeout=CMD_TIMEOUT):
    """`python -m bie_mpi.sweep ARGS` (list, run, merge) with the MPI test environment."""
    return run_command([python_executable(), "-m", "bie_mpi.sweep", *map(str, args)], env=sweep_env(), timeout=timeout,
                       cwd=cwd)


def sweep_env():
    """The MPI test environment (complex build), with BIE_MPIRUN naming the mpirun the runner starts."""
    return mpi_env("complex", {"BIE_MPIRUN": mpirun_executable() or "mpirun"})


def ok(res):
    """res, after asserting it exited 0 (its output in the message otherwise)."""
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    return res


def write_spec(folder, spec=None, **changes):
    """folder/spec.yaml: TINY (or `spec`) with top-level keys replaced by `changes`."""
    folder.mkdir(parents=True, exist_ok=True)
    spec = dict(TINY if spec is None else spec, **changes)
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def task_files(folder):
    """The task files under their final names in the sweep's output folder, sorted."""
    return sorted((folder / "out").glob("task_*.h5"))
