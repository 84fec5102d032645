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
from .estimate import task_seconds
from .spec import FRICTION_KEY, SweepError, label, task_name, task_path, tasks
from .status import DONE, task_state

# Seconds a stopped task's process group gets after SIGTERM before SIGKILL.
STOP_GRACE = 5.0


def _summary(spec, folder, params):
    """`label K_II/K_st(0)/K_III/K_st(90) (iterations)` per friction value, from the task file."""
    import h5py
    parts = []
    try:
        with h5py.File(task_path(spec, folder, params), "r") as f:
            for friction in spec[FRICTION_KEY]:
                a = f[f"{label(friction)}/sif"].attrs
                it = f"{label(friction)}/convergence"
                iters = f" ({int(f[it].attrs['iterations'])} it)" if it in f else ""
                parts.append(f"{label(friction)} {a['KII_max_over_static_beta0']:.4f}/"
                             f"{a['KIII_max_over_static_beta90']:.4f}{iters}")
    except (OSError, KeyError):
        return "(task file unreadable)"
    return ", ".join(parts)


def _eta(done_est, done_wall, todo_est, running, jobs):
    """Seconds left: the estimates of what is left, scaled by measured / estimated so far, over `jobs`."""
    if done_est <= 0:
        return None
    rate = done_wall / done_est
    return rate * (todo_est + sum(j["estimate"] for j in running) / 2) / jobs


def _launch(spec_path, spec, folder, task_id, params, ranks, force):
    mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
    cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path, str(task_id)]
    if force:
        cmd.append("--force")
    log_path = os.path.join(folder, spec["output"], task_name(params, spec) + ".log")
    os.makedirs(os.path.dirname(log_path), exist_ok=True)
    log = open(log_path, "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    return {"id": task_id, "params": params, "proc": proc, "log": log, "log_path": log_path,
            "start": time.perf_counter()}


def _finished(job, spec, folder):
    """One line for a task that ended: its own wall time and, when done, its SIFs and iterations."""
    job["log"].close()
    job["wall"] = time.perf_counter() - job["start"]
    if job["proc"].returncode:
        with open(job["log_path"]) as fh:
            lines = [x.strip() for x in fh if x.strip() and not x.startswith("---")]
        ours = [x for x in lines if x.startswith("bie_mpi")]
        return (f"task {job['id']} failed (exit {job['proc'].returncode}, {job['wall']:.1f} s): "
                f"{(ours or lines or [''])[-1]} [log {job['log_path']}]")
    return f"task {job['id']} done in {job['wall']:.1f} s: {_summary(spec, folder, job['params'])}"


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
    est = {t: task_seconds(spec, base, p, ranks) for t, p in todo}
    print(f"bie_mpi.sweep: {len(selected)} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s); "
          f"estimate {_clock(sum(est.values()) / jobs)}", flush=True)
    running, failed, n_done, t0 = [], [], 0, time.perf_counter()
    done_est = done_wall = 0.0
    signals.install_signal_handlers()
    try:
        while todo or running:
            while todo and len(running) < jobs:
                running.append(_launch(spec_path, spec, folder, *todo.pop(0), ranks, force))
                running[-1]["estimate"] = est[running[-1]["id"]]
            time.sleep(0.2)
            for job in [j for j in running if j["proc"].poll() is not None]:
                running.remove(job)
                line = _finished(job, spec, folder)
                n_done += 1
                done_est, done_wall = done_est + job["estimate"], done_wall + job["wall"]
                left = _eta(done_est, done_wall, sum(est[t] for t, _ in todo), running, jobs)
                print(f"bie_mpi.sweep: [{n_done}/{len(est)}, {_clock(time.perf_counter() - t0)}"
                      f"{'' if left is None else ', ETA ' + _clock(left)}] {line}", flush=True)
                if job["proc"].returncode:
                    failed.append(job["id"])
    except signals.Interrupted as exc:
        _stop(running)
        print(f"bie_mpi.sweep: error: stopped by {exc}; {len(running)} running task(s) stopped, "
              f"{len(todo)} not started", file=sys.stderr, flush=True)
        return exc.exit_status
    return 1 if failed else 0


def _clock(seconds):
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 else \
        f"{seconds // 60}:{seconds % 60:02d}"


def parse_ids(text, n):
    ids = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            ids.update(range(max(0, int(lo)), min(n - 1, int(hi or lo)) + 1))
        except ValueError:
            raise SweepError(f"--tasks {text!r}: must be ids and ranges, e.g. 0-9,12") from None
    return sorted(ids)
