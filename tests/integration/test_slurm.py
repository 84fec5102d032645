"""A real scheduler: a one-node SLURM cluster on localhost (scripts/slurm_localhost.sh) runs a 2-task
array of jobs/sweep.sbatch submitted with `sbatch --wait`; both task files appear and merge.

Skipped, with the reason printed, only where SLURM cannot run: no `sbatch` (Debian: apt-get install
slurm-wlm munge libpmix-dev; scripts/setup.sh does it as root) or the cluster does not start
(e.g. not root). `sbatch --wait` polls at ~2, 10, 42 s after submission, so the test polls `squeue`
itself and gives `sbatch --wait` a few seconds to return after the queue is empty (its exit code is
then checked; otherwise the job states and exit codes come from `scontrol show job`).
"""
import os
import re
import shutil
import subprocess
import time

import h5py
import pytest
import yaml

from mpi_util import REPO_ROOT, has_scalar, mpi_env, python_executable, run_command, skip_reason

SCRIPT = REPO_ROOT / "scripts" / "slurm_localhost.sh"
SBATCH = REPO_ROOT / "jobs" / "sweep.sbatch"
START_TIMEOUT = 120     # the script itself gives up after 60 s; here ~2 s
STOP_TIMEOUT = 60
JOB_TIMEOUT = 300       # the 2-task array: ~10 s here (tasks run one after the other on 2 cores)
WAIT_GRACE = 2          # seconds for `sbatch --wait` to notice the end after squeue is empty
CMD_TIMEOUT = 30


def _skip(reason):
    print(f"test_slurm: SKIPPED: {reason}")
    pytest.skip(reason)


@pytest.fixture
def cluster(tmp_path):
    if not has_scalar("complex"):
        _skip(skip_reason("complex"))
    if shutil.which("sbatch") is None or shutil.which("slurmctld") is None:
        _skip("SLURM is not installed (no sbatch/slurmctld): apt-get install slurm-wlm munge libpmix-dev "
              "(scripts/setup.sh installs them when run as root)")
    folder = tmp_path / "slurm"
    t0 = time.perf_counter()
    res = run_command(["bash", SCRIPT, "start", folder], timeout=START_TIMEOUT)
    if res.returncode != 0:
        run_command(["bash", SCRIPT, "stop", folder], timeout=STOP_TIMEOUT)
        lines = [x for x in res.stderr.splitlines() if "ERROR" in x] or res.stderr.strip().splitlines()[-1:]
        _skip(f"the one-node SLURM cluster cannot start here: {lines[0] if lines else 'exit %d' % res.returncode}")
    print(f"test_slurm: cluster up in {time.perf_counter() - t0:.1f} s")
    env = mpi_env("complex", {"SLURM_CONF": str(folder / "slurm.conf")})
    try:
        yield env
    finally:
        t1 = time.perf_counter()
        stop = run_command(["bash", SCRIPT, "stop", folder], timeout=STOP_TIMEOUT)
        print(f"test_slurm: cluster stopped in {time.perf_counter() - t1:.1f} s (exit {stop.returncode})")


def _queue_empty(env):
    res = run_command(["squeue", "-h", "-o", "%i %T"], env=env, timeout=CMD_TIMEOUT)
    assert res.returncode == 0, res.stderr
    return not res.stdout.strip()


def _job_states(env, job_id):
    res = run_command(["scontrol", "-o", "show", "job", job_id], env=env, timeout=CMD_TIMEOUT)
    return re.findall(r"JobId=\S+ .*?ArrayTaskId=(\S+).*?JobState=(\S+).*?ExitCode=(\S+)", res.stdout)


def test_sbatch_array_sweep(cluster, tmp_path):
    env = cluster
    out = tmp_path / "sweep"
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({
        "base": str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"),
        "vary": {"load.k2a": [0.0, 1.0], "mesh.n_front": [64]},
        "friction": [None, 0.3],
        "contact": {"normal_pressure": 1.0},
        "output": str(out),
    }, sort_keys=False))
    count = run_command([python_executable(), "-m", "bie_mpi.sweep", "list", spec, "--count"], env=env,
                        timeout=CMD_TIMEOUT, cwd=REPO_ROOT)
    assert count.returncode == 0 and count.stdout.strip() == "2", count.stdout + count.stderr
    logs = tmp_path / "logs"
    logs.mkdir()
    cmd = ["sbatch", "--wait", "--parsable", "--array=0-1", f"--output={logs}/slurm-%A_%a.out",
           f"--export=ALL,SPEC={spec}", str(SBATCH)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, cwd=REPO_ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        time.sleep(0.5)
        deadline = time.monotonic() + JOB_TIMEOUT
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list(out.glob("task_*.h5"))) == 2 and _queue_empty(env):
                break
            time.sleep(0.5)
        ran = time.perf_counter() - t0
        try:
            stdout, stderr = proc.communicate(timeout=WAIT_GRACE)
            waited = True
        except subprocess.TimeoutExpired:           # sbatch --wait would only look again at ~42 s
            os.killpg(proc.pid, 15)
            stdout, stderr = proc.communicate(timeout=30)
            waited = False
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait(timeout=30)
    job_logs = "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(logs.glob("*.out")))
    if waited:
        assert proc.returncode == 0, f"sbatch --wait exited {proc.returncode}\n{stdout}\n{stderr}\n{job_logs}"
        job_id = stdout.strip().split(";")[0]
    else:
        job_id = (stdout.strip().split(";")[0]
                  or re.search(r"slurm-(\d+)_", next(logs.glob("*.out")).name).group(1))
    states = _job_states(env, job_id)
    print(f"test_slurm: array job {job_id} done in {ran:.1f} s after submission "
          f"({'sbatch --wait returned' if waited else 'squeue polled; sbatch --wait stopped'}); states {states}")
    assert sorted(states) == [("0", "COMPLETED", "0:0"), ("1", "COMPLETED", "0:0")], f"{states}\n{job_logs}"
    files = sorted(p.name for p in out.glob("task_*.h5"))   # named by the values of load.k2a (n_front: one)
    assert files == ["task_load.k2a=0.0.h5", "task_load.k2a=1.0.h5"], f"{files}\n{job_logs}"
    assert job_logs.count("sweep.sbatch: job") == 2 and "2 ranks" in job_logs, job_logs
    with h5py.File(out / "task_load.k2a=1.0.h5", "r") as f:
        assert f.attrs["mpi_size"] == 2                     # mpirun -n $SLURM_NTASKS inside the allocation
    merged = tmp_path / "merged.h5"
    res = run_command([python_executable(), "-m", "bie_mpi.sweep", "merge", spec, merged], env=env,
                      timeout=CMD_TIMEOUT, cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    with h5py.File(merged, "r") as f:
        assert list(f["curves/a_over_b=1/no_contact/k2a"][()]) == [0.0, 1.0]
        assert list(f["curves/a_over_b=1/k_tau=0.3/task"][()]) == [0, 1]
