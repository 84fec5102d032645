"""The local runner: every task not `done` as `mpirun -n R python -m bie_mpi.sweep task`, N at a time.

Each task's output (stdout and stderr of its mpirun) goes to a log file next to its task file
(`<task name>.log`); a failed task prints its own last `bie_mpi` line. SIGTERM / SIGINT to the
runner stops its running tasks too (each is its own process group: mpirun and its ranks), then the
runner exits with 128 + signal.
"""
import os
import signal
import subprocess
import sys
import time

from ...runtime import signals
from .spec import SweepError, task_name, tasks
from .status import DONE, task_state

# Seconds a stopped task's process group gets after SIGTERM before SIGKILL.
STOP_GRACE = 5.0


def _launch(spec_path, spec, folder, task_id, params, ranks, force):
    mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
    cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path, str(task_id)]
    if force:
        cmd.append("--force")
    log_path = os.path.join(folder, spec["output"], task_name(params, spec) + ".log")
    os.makedirs(os.path.dirname(log_path), exist_ok=True)
    log = open(log_path, "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    return {"id": task_id, "proc": proc, "log": log, "log_path": log_path, "start": time.perf_counter()}


def _finished(job):
    """One line for a task that ended."""
    job["log"].close()
    with open(job["log_path"]) as fh:
        lines = [x.strip() for x in fh if x.strip() and not x.startswith("---")]
    wall = time.perf_counter() - job["start"]
    if job["proc"].returncode:
        ours = [x for x in lines if x.startswith("bie_mpi")]
        return (f"bie_mpi.sweep: task {job['id']} failed (exit {job['proc'].returncode}, {wall:.0f} s): "
                f"{(ours or lines or [''])[-1]} [log {job['log_path']}]")
    return f"bie_mpi.sweep: task {job['id']} done ({wall:.0f} s)"


def _stop(running):
    """SIGTERM to every running task's process group, SIGKILL after STOP_GRACE."""
    for job in running:
        try:
            os.killpg(job["proc"].pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + STOP_GRACE
    for job in running:
        try:
            job["proc"].wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(job["proc"].pid, signal.SIGKILL)
            job["proc"].wait()


def run_all(spec_path, spec, base, folder, jobs, ranks, only, force=False):
    """Run every selected task that is not done (all selected with `force`); 1 when one failed."""
    if jobs < 1 or ranks < 1:
        raise SweepError(f"--jobs {jobs} --ranks {ranks}: both must be >= 1")
    selected = [(t, p) for t, p in tasks(spec) if only is None or t in only]
    todo = [(t, p) for t, p in selected if force or task_state(spec, base, folder, p)[0] != DONE]
    print(f"bie_mpi.sweep: {len(selected)} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s)", flush=True)
    running, failed = [], []
    signals.install_signal_handlers()
    try:
        while todo or running:
            while todo and len(running) < jobs:
                running.append(_launch(spec_path, spec, folder, *todo.pop(0), ranks, force))
            time.sleep(0.2)
            for job in [j for j in running if j["proc"].poll() is not None]:
                running.remove(job)
                print(_finished(job), flush=True)
                if job["proc"].returncode:
                    failed.append(job["id"])
    except signals.Interrupted as exc:
        _stop(running)
        print(f"bie_mpi.sweep: error: stopped by {exc}; {len(running)} running task(s) stopped, "
              f"{len(todo)} not started", file=sys.stderr, flush=True)
        return exc.exit_status
    return 1 if failed else 0


def parse_ids(text, n):
    ids = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            ids.update(range(max(0, int(lo)), min(n - 1, int(hi or lo)) + 1))
        except ValueError:
            raise SweepError(f"--tasks {text!r}: must be ids and ranges, e.g. 0-9,12") from None
    return sorted(ids)
