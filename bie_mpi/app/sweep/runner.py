"""The local runner: every task not `done`, run by workers `mpirun -n R python -m bie_mpi.sweep task SPEC IDS`,
N workers at a time, each over its share of the tasks in one MPI start-up (app.sweep.cli: the worker
keeps a mesh's static rows from task to task).

Each task's output (the worker's lines between its `MARK start` and `MARK end` lines) goes to a log file
next to its task file (`<task name>.log`); a failed task prints its own last `bie_mpi` line. A worker
that dies takes only its running task with it: the tasks it had not started go to a new worker.
SIGTERM / SIGINT to the runner stops its workers too (each is its own process group: mpirun and its
ranks), then the runner exits with 128 + signal.
"""
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time

from ...runtime import signals
from .estimate import START, task_seconds
from .spec import (FRICTION_KEY, MARK, SweepError, expand_ids, id_ranges, label, spec_case, task_name, task_path,
                   tasks)
from .status import DONE, task_state

# Seconds a stopped worker's process group gets after SIGTERM before SIGKILL.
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
    return rate * (todo_est + running / 2) / jobs


def chunks_by_cost(spec, base, todo, jobs, seconds):
    """The workers' shares: the tasks grouped by their petsc_options (a worker starts PETSc once), each
    group dealt to at most `jobs` workers longest first, each task to the least loaded by the estimated
    `seconds` {task: s} (greedy LPT), in task order within a worker (consecutive tasks share a mesh:
    app.sweep.tasks.StaticRows). The seed sweep's task times (fourth stop), two workers: 302.6 / 307.5 s
    dealt so, 295.3 / 314.9 s round-robin; the fifth stop's 280.7 / 296.7 s, the cost model's error on single
    tasks (docs/performance.md, "The seed sweep")."""
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    groups = {}
    for t, p in todo:
        groups.setdefault(spec_case(spec, base, p, first)["petsc_options"], []).append((t, p))
    out = []
    for group in groups.values():
        n = min(jobs, len(group))
        shares, load = [[] for _ in range(n)], [0.0] * n
        for t, p in sorted(group, key=lambda tp: (-seconds[tp[0]], tp[0])):
            w = load.index(min(load))
            shares[w].append((t, p))
            load[w] += seconds[t]
        out += [sorted(c, key=lambda tp: tp[0]) for c in shares]
    return out


class Worker:
    """One `sweep task SPEC IDS` process group; a thread feeds its output lines to the runner's queue."""

    def __init__(self, spec_path, spec, folder, chunk, ranks, force, events, env=None):
        self.spec, self.folder, self.params = spec, folder, dict(chunk)
        self.left = [t for t, _ in chunk]                 # not yet ended
        self.current, self.log, self.pending, self.closing = None, None, [], None
        mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
        ids = id_ranges(self.left)
        cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path, ids]
        if force:
            cmd.append("--force")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     start_new_session=True, bufsize=1, env=env)
        threading.Thread(target=self._read, args=(events,), daemon=True).start()

    def _read(self, events):
        for line in self.proc.stdout:
            events.put((self, line))
        events.put((self, None))

    def log_path(self, task_id):
        return os.path.join(self.folder, self.spec["output"], task_name(self.params[task_id], self.spec) + ".log")

    def start(self, task_id):
        """The task's log opened (with the worker's lines since the last task); its clock started."""
        path = self.log_path(task_id)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self.current, self.log, self.t0 = task_id, open(path, "w"), time.perf_counter()
        self.log.writelines(self.pending)
        self.pending = []
        self.log.flush()

    def write(self, line):
        if self.log:
            self.log.write(line)
            self.log.flush()
        else:
            self.pending.append(line)

    def end(self, rc):
        """The task that ended with exit status rc: (task id, wall seconds, rc) with its log closed; for a
        failed task None, its log kept open for the lines still on their way (mpirun forwards stderr
        apart from stdout, so an error line may come after the end line) until `settle`."""
        task_id, wall = self.current, time.perf_counter() - self.t0
        self.current = None
        self.left.remove(task_id)
        if rc:
            self.closing = (task_id, wall, rc)
            return None
        self.log.close()
        self.log = None
        return task_id, wall, rc

    def settle(self):
        """The failed task whose log was kept open, its log now closed (at the next start or the end)."""
        done, self.closing = self.closing, None
        if done:
            self.log.close()
            self.log = None
        return done


def _failure(task_id, rc, wall, log_path):
    with open(log_path) as fh:                                  # (without mpirun's colour codes)
        lines = [x for x in (re.sub(r"\x1b\[[0-9;]*m", "", y).strip() for y in fh) if x and not x.startswith("---")]
    ours = [x for x in lines if x.startswith("bie_mpi")]
    return f"task {task_id} failed (exit {rc}, {wall:.1f} s): {(ours or lines or [''])[-1]} [log {log_path}]"


def _stop(workers):
    """SIGTERM to every worker's process group, SIGKILL after STOP_GRACE."""
    for w in workers:
        try:
            os.killpg(w.proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + STOP_GRACE
    for w in workers:
        try:
            w.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(w.proc.pid, signal.SIGKILL)
            w.proc.wait()


def handle_output(w, line, workers, chunks, finished):
    """One line of worker w's output (None: it ended): a task's start or end, or a line of its log.
    A worker that ended with tasks left died in one: that task failed, the rest go to a new worker."""
    if line is None:
        rc = w.proc.wait()
        workers.remove(w)
        _settle(w, finished)
        if w.left:
            if w.current is None:                              # before its first task
                w.start(w.left[0])
            w.end(rc or 1)
            _settle(w, finished)
            if w.left:
                chunks.insert(0, [(t, w.params[t]) for t in w.left])
        return
    mark = line.find(MARK)                                     # (mpirun may put a colour reset before it)
    if mark < 0:
        w.write(line)
        return
    task_id, what, *rc = line[mark:].split()[1:]
    if what == "start":
        _settle(w, finished)
        w.start(int(task_id))
    else:
        done = w.end(int(rc[0]))
        if done:
            finished(*done, w)


def _settle(w, finished):
    done = w.settle()
    if done:
        finished(*done, w)


def run_all(spec_path, spec, base, folder, jobs, ranks, only, force=False):
    """Run every selected task that is not done (all selected with `force`); 1 when one failed."""
    if jobs < 1 or ranks < 1:
        raise SweepError(f"--jobs {jobs} --ranks {ranks}: both must be >= 1")
    selected = [(t, p) for t, p in tasks(spec) if only is None or t in only]
    todo = [(t, p) for t, p in selected if force or task_state(spec, base, folder, p)[0] != DONE]
    # a worker starts once: its tasks after the first do not pay the start-up
    meshes = {}
    est = {t: task_seconds(spec, base, p, ranks, meshes) - START for t, p in todo}
    chunks = chunks_by_cost(spec, base, todo, jobs, est)
    print(f"bie_mpi.sweep: {len(selected)} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s); "
          f"estimate {_clock((sum(est.values()) + START * len(chunks)) / jobs)}", flush=True)
    events, workers, failed, n_done, t0 = queue.Queue(), [], [], 0, time.perf_counter()
    done_est = done_wall = 0.0
    signals.install_signal_handlers()

    def finished(task_id, wall, rc, w):
        nonlocal n_done, done_est, done_wall
        n_done += 1
        done_est, done_wall = done_est + est[task_id], done_wall + wall
        todo_est = sum(est[t] for c in chunks for t, _ in c) + sum(est[t] for x in workers for t in x.left)
        left = _eta(done_est, done_wall, todo_est, sum(est[x.current] for x in workers if x.current is not None), jobs)
        line = (_failure(task_id, rc, wall, w.log_path(task_id)) if rc else
                f"task {task_id} done in {wall:.1f} s: {_summary(spec, folder, w.params[task_id])}")
        print(f"bie_mpi.sweep: [{n_done}/{len(est)}, {_clock(time.perf_counter() - t0)}"
              f"{'' if left is None else ', ETA ' + _clock(left)}] {line}", flush=True)
        if rc:
            failed.append(task_id)

    try:
        while chunks or workers:
            while chunks and len(workers) < jobs:
                workers.append(Worker(spec_path, spec, folder, chunks.pop(0), ranks, force, events, worker_env(jobs, ranks)))
            try:
                handle_output(*events.get(timeout=0.2), workers, chunks, finished)
            except queue.Empty:
                pass
    except signals.Interrupted as exc:
        _stop(workers)
        running = len(workers)
        not_started = sum(len(w.left) for w in workers) - running + sum(len(c) for c in chunks)
        print(f"bie_mpi.sweep: error: stopped by {exc}; {running} running task(s) stopped, "
              f"{not_started} not started", file=sys.stderr, flush=True)
        return exc.exit_status
    return 1 if failed else 0


def worker_env(jobs, ranks, cores=None):
    """A worker's environment: the cores shared out as BLAS/OpenMP threads per rank, max(1, cores // (jobs × ranks)),
    where the user has not set them. A one-rank worker would otherwise start a BLAS thread per core, and
    `--jobs 2 --ranks 1` run four threads on two cores (runtime.environment limits only ranks of a larger world).
    With several workers OpenMPI must not bind: each mpirun binds its ranks from core 0 on (by core up to 2 ranks),
    so two one-rank workers shared core 0 and took 3–5× as long per task (OMPI_MCA_hwloc_base_binding_policy)."""
    cores = len(os.sched_getaffinity(0)) if cores is None else cores
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        env.setdefault(var, str(max(1, cores // (jobs * ranks))))
    if jobs > 1:
        env.setdefault("OMPI_MCA_hwloc_base_binding_policy", "none")
    return env


def _clock(seconds):
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 else \
        f"{seconds // 60}:{seconds % 60:02d}"


def parse_ids(text, n):
    """The ids of --tasks that exist (0..n−1), sorted, each once."""
    return sorted({i for i in expand_ids(text, "--tasks") if 0 <= i < n})
