"""The local runner: every task not `done`, run by workers `mpirun -n R python -m bie_mpi.sweep task SPEC IDS
--feed`, N workers at a time, each over the tasks it is fed one by one as it frees up (TaskPool) in one
MPI start-up (app.sweep.cli: the worker keeps a mesh's static rows from task to task).

Each task's output (the worker's lines between its `MARK start` and `MARK end` lines) goes to a log file
next to its task file (`<task name>.log`); a failed task prints its own last `bie_mpi` line. A worker
that dies takes only its running task with it: the tasks it had not started go to the next worker.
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
from .pool import task_pools
from .spec import FRICTION_KEY, MARK, SweepError, expand_ids, id_ranges, label, task_name, task_path, tasks
from .status import DONE, task_state

# Seconds a stopped worker's process group gets after SIGTERM before SIGKILL.
STOP_GRACE = 5.0


def task_summary(spec, folder, params):
    """`label K_II/K_st(0)/K_III/K_st(90) (iterations)` per friction value, from the task file, with
    `NOT CONVERGED (how it stopped)` after a loop that stopped unconverged (its file says converged = False)."""
    import h5py
    parts = []
    try:
        with h5py.File(task_path(spec, folder, params), "r") as f:
            for friction in spec[FRICTION_KEY]:
                a = f[f"{label(friction)}/sif"].attrs
                it = f"{label(friction)}/convergence"
                conv = f[it].attrs if it in f else {}
                iters = f" ({int(conv['iterations'])} it)" if it in f else ""
                why = f" ({conv['stopped']})" if "stopped" in conv else ""
                failed = "" if bool(a.get("converged", True)) else f" NOT CONVERGED{why}"
                parts.append(f"{label(friction)} {a['KII_max_over_static_beta0']:.4f}/"
                             f"{a['KIII_max_over_static_beta90']:.4f}{iters}{failed}")
    except (OSError, KeyError):
        return "(task file unreadable)"
    return ", ".join(parts)


def _eta(done_est, done_wall, todo_est, running, jobs):
    """Seconds left: the estimates of what is left, scaled by measured / estimated so far, over `jobs`."""
    if done_est <= 0:
        return None
    rate = done_wall / done_est
    return rate * (todo_est + running / 2) / jobs


class Worker:
    """One `sweep task SPEC IDS --feed` process group, fed its tasks one at a time from its pool on its
    standard input (IDS: those it may be given); a thread feeds its output lines to the runner's queue."""

    def __init__(self, spec_path, spec, folder, pool, ranks, force, events, env=None):
        self.spec, self.folder, self.pool, self.params = spec, folder, pool, {}
        self.left, self.last, self.ran = [], None, 0     # fed and not yet ended; the last one fed; started
        self.current, self.log, self.pending, self.closing = None, None, [], None
        mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
        cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path,
               id_ranges(sorted(t for t, _ in pool.left)), "--feed"]
        if force:
            cmd.append("--force")
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, start_new_session=True, bufsize=1, env=env)
        threading.Thread(target=self._read, args=(events,), daemon=True).start()
        self.feed()

    def feed(self):
        """The worker's next task from its pool (TaskPool.take) on its input; with the pool empty, its input
        closed: it ends after its current task."""
        try:
            if not self.pool:
                self.proc.stdin.close()
                return
            task_id, params = self.pool.take(self.last)
            self.params[task_id], self.last = params, task_id
            self.left.append(task_id)
            self.proc.stdin.write(f"{task_id}\n")
            self.proc.stdin.flush()
        except OSError:                 # it has died: its end of output says so (handle_output)
            pass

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
        self.ran += 1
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


def handle_output(w, line, workers, finished):
    """One line of worker w's output (None: it ended): a task's start or end (then its next task fed), or a
    line of its log. A worker that ended with a task left died in it: that task failed; a task fed but not
    started goes back to the pool, unless the worker never started one (it cannot start: the task fails)."""
    if line is None:
        rc = w.proc.wait()
        workers.remove(w)
        _settle(w, finished)
        if w.left:
            if w.current is None and w.ran:
                w.pool.give_back(w.left[0], w.params[w.left[0]])
                return
            if w.current is None:                              # before its first task
                w.start(w.left[0])
            w.end(rc or 1)
            _settle(w, finished)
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
        w.feed()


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
    pools = task_pools(spec, base, todo, est)
    starts = max(min(jobs, len(todo)), len(pools))
    print(f"bie_mpi.sweep: {len(selected)} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s); "
          f"estimate {_clock((sum(est.values()) + START * starts) / jobs)}", flush=True)
    events, workers, failed, n_done, t0 = queue.Queue(), [], [], 0, time.perf_counter()
    done_est = done_wall = 0.0
    signals.install_signal_handlers()

    def finished(task_id, wall, rc, w):
        nonlocal n_done, done_est, done_wall
        n_done += 1
        done_est, done_wall = done_est + est[task_id], done_wall + wall
        todo_est = sum(est[t] for p in pools for t, _ in p.left) + sum(est[t] for x in workers for t in x.left)
        left = _eta(done_est, done_wall, todo_est, sum(est[x.current] for x in workers if x.current is not None), jobs)
        line = (_failure(task_id, rc, wall, w.log_path(task_id)) if rc else
                f"task {task_id} done in {wall:.1f} s: {task_summary(spec, folder, w.params[task_id])}")
        print(f"bie_mpi.sweep: [{n_done}/{len(est)}, {_clock(time.perf_counter() - t0)}"
              f"{'' if left is None else ', ETA ' + _clock(left)}] {line}", flush=True)
        if rc:
            failed.append(task_id)

    try:
        while any(pools) or workers:
            pool = next((p for p in pools if p), None)
            while pool is not None and len(workers) < jobs:
                workers.append(Worker(spec_path, spec, folder, pool, ranks, force, events, worker_env(jobs, ranks)))
                pool = next((p for p in pools if p), None)
            try:
                handle_output(*events.get(timeout=0.2), workers, finished)
            except queue.Empty:
                pass
    except signals.Interrupted as exc:
        _stop(workers)
        running = sum(len(w.left) for w in workers)      # given to a worker: started, or read while it starts up
        not_started = sum(len(p) for p in pools)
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
