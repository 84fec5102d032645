"""app.sweep.runner in process: the worker's output cut into the tasks' logs at its start/end lines, a
failed task's late stderr line (forwarded apart from stdout) kept in its log before its summary, a
worker that dies in a task failing that task only, each worker fed its next task as it ends one: the
longest left on its mesh, else the longest left; a task's summary line names an unconverged loop."""
from pathlib import Path

from bie_mpi.app.sweep.pool import TaskPool, task_pools
from bie_mpi.app.sweep.runner import Worker, handle_output, task_summary
from bie_mpi.app.sweep.spec import MARK


class _Input:
    """A worker's standard input: the lines written, and whether it was closed."""
    def __init__(self):
        self.lines, self.closed = [], False

    def write(self, text):
        self.lines.append(text)

    def flush(self):
        pass

    def close(self):
        self.closed = True


class _Proc:
    def __init__(self, rc):
        self.rc, self.stdin = rc, _Input()

    def wait(self):
        return self.rc


def _worker(tmp_path, ids, rc, seconds=None):
    """A Worker as the runner holds one, fed from a pool of `ids` (estimates: `seconds`, by default longest
    first in id order; one mesh), without its process (its output lines are given by hand)."""
    seconds = seconds or {t: -float(t) for t in ids}
    w = Worker.__new__(Worker)
    w.pool = TaskPool([(t, {}) for t in ids], seconds, {t: 0 for t in ids})
    w.params, w.left, w.last, w.ran = {}, [], None, 0
    w.current, w.log, w.pending, w.closing = None, None, [], None
    w.proc = _Proc(rc)
    w.log_path = lambda t: str(tmp_path / f"{t}.log")
    w.feed()
    return w


def _feed(w, lines):
    """Finished calls as (task, rc, the task's log when it was reported)."""
    calls, workers = [], [w]

    def finished(task_id, wall, rc, worker):
        calls.append((task_id, rc, open(worker.log_path(task_id)).read()))

    for line in lines:
        handle_output(w, line, workers, finished)
    return calls


def test_a_failed_tasks_late_error_line_is_in_its_log_and_summary(tmp_path):
    w = _worker(tmp_path, [0, 1], rc=1)
    calls = _feed(w, [f"{MARK} 0 start\n", "bie_mpi: working\n", f"{MARK} 0 end 1\n",
                      "bie_mpi.sweep: error: late\n", f"{MARK} 1 start\n", "bie_mpi: two\n",
                      f"\x1b[0m{MARK} 1 end 0\n", None])
    assert calls == [(0, 1, "bie_mpi: working\nbie_mpi.sweep: error: late\n"), (1, 0, "bie_mpi: two\n")]
    assert w.left == [] and w.proc.stdin.lines == ["0\n", "1\n"] and w.proc.stdin.closed


def test_a_worker_dying_in_a_task_fails_it_and_leaves_the_rest_in_the_pool(tmp_path):
    w = _worker(tmp_path, [3, 4, 5], rc=137)
    calls = _feed(w, [f"{MARK} 3 start\n", f"{MARK} 3 end 0\n", f"{MARK} 4 start\n", "killed\n", None])
    assert calls == [(3, 0, ""), (4, 137, "killed\n")]
    assert w.pool.left == [(5, {})] and not w.proc.stdin.closed


def test_a_task_fed_to_a_worker_that_dies_between_tasks_goes_back(tmp_path):
    """Fed but not started: back to the pool when the worker had run a task (it ended between two); failed when
    it had run none (it cannot start: a new worker would fail the same way)."""
    w = _worker(tmp_path, [3, 4], rc=1)
    assert _feed(w, [f"{MARK} 3 start\n", f"{MARK} 3 end 0\n", None]) == [(3, 0, "")]
    assert w.pool.left == [(4, {})]
    w = _worker(tmp_path, [3, 4], rc=1)
    assert _feed(w, ["ImportError: no petsc4py\n", None]) == [(3, 1, "ImportError: no petsc4py\n")]
    assert w.pool.left == [(4, {})]


def test_workers_share_the_cores_as_blas_threads(monkeypatch):
    """--jobs × --ranks processes get cores // (jobs × ranks) BLAS threads each (at least 1); a value the
    user set is kept."""
    from bie_mpi.app.sweep.runner import worker_env
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        monkeypatch.delenv(var, raising=False)
    assert worker_env(2, 1, cores=2)["OPENBLAS_NUM_THREADS"] == "1"
    assert worker_env(1, 1, cores=2)["OMP_NUM_THREADS"] == "2"
    assert worker_env(1, 2, cores=8)["OPENBLAS_NUM_THREADS"] == "4"
    assert worker_env(4, 4, cores=2)["OPENBLAS_NUM_THREADS"] == "1"
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    assert worker_env(2, 1, cores=2)["OPENBLAS_NUM_THREADS"] == "3"


def test_several_workers_are_not_bound_to_the_same_core(monkeypatch):
    """OpenMPI binds each mpirun's ranks from core 0 on: with several workers the runner asks it not to bind (two
    one-rank workers on core 0 took 3-5x as long per task); a single worker keeps OpenMPI's binding."""
    from bie_mpi.app.sweep.runner import worker_env
    monkeypatch.delenv("OMPI_MCA_hwloc_base_binding_policy", raising=False)
    assert worker_env(2, 1, cores=2)["OMPI_MCA_hwloc_base_binding_policy"] == "none"
    assert "OMPI_MCA_hwloc_base_binding_policy" not in worker_env(1, 2, cores=2)


def test_a_worker_is_fed_the_longest_task_left_on_its_mesh_then_the_longest_left():
    """TaskPool.take: the longest by the estimates on the mesh of the worker's last task, then the longest of
    any mesh; every task once. Two workers taking as they free up end within the shortest task of each other,
    the two long tasks taken first (last, they would leave one worker 3 units after the other)."""
    seconds = {0: 1.0, 1: 5.0, 2: 3.0, 3: 4.0, 4: 2.0}
    pool = TaskPool([(t, {}) for t in seconds], seconds, {0: "a", 1: "a", 2: "a", 3: "b", 4: "b"})
    assert [t for t, _ in (pool.take(), pool.take(1), pool.take(2), pool.take(0), pool.take(0))] == [1, 2, 0, 3, 4]
    assert not pool
    times = {0: 12.0, 1: 9.0, **{t: 1.0 for t in range(2, 22)}}
    pool, clocks, last = TaskPool([(t, {}) for t in times], times, {t: t % 2 for t in times}), [0.0, 0.0], [None, None]
    while pool:
        w = clocks.index(min(clocks))                 # the worker that frees up first asks
        last[w] = pool.take(last[w])[0]
        clocks[w] += times[last[w]]
    assert abs(clocks[0] - clocks[1]) <= min(times.values())


def test_the_pools_group_the_tasks_by_their_petsc_options():
    """A worker starts PETSc once: one pool per petsc_options (one for the seed sweep), every task in one."""
    from bie_mpi.app.sweep.spec import check_spec
    spec, base, _, todo = check_spec(str(Path(__file__).parents[3] / "jobs" / "seed_figs.yaml"))
    pools = task_pools(spec, base, todo[:5], {t: 1.0 for t, _ in todo[:5]})
    assert len(pools) == 1 and sorted(t for t, _ in pools[0].left) == [t for t, _ in todo[:5]]


def test_summary_names_an_unconverged_loop(tmp_path):
    """The runner's `task N done` line: K ratios and iterations per friction value, and NOT CONVERGED after
    a loop whose file says converged = False (a/b = 2, k2a 1, contact.step 2.8, kτ 0.02 ran to max_iter with
    K/K_st ~ 1e6: benchmarks/contact_step_band.yaml; it now stops as stalled after 496), with how it stopped
    when the file says, not after a converged one or the no-contact run."""
    import h5py
    spec = {"vary": {"load.k2a": [1.0]}, "output": "out", "friction": [None, 0.02, 0.3]}
    (tmp_path / "out").mkdir()
    with h5py.File(tmp_path / "out" / "task_base.h5", "w") as f:
        for name, conv, it in (("no_contact", None, None), ("k_tau=0.02", False, 3000), ("k_tau=0.3", True, 125)):
            a = f.create_group(f"{name}/sif").attrs
            a["KII_max_over_static_beta0"], a["KIII_max_over_static_beta90"] = 1.25, 0.5
            if conv is not None:
                a["converged"] = conv
                f.create_group(f"{name}/convergence").attrs["iterations"] = it
    line = task_summary(spec, str(tmp_path), {"load.k2a": 1.0})
    assert line == ("no_contact 1.2500/0.5000, k_tau=0.02 1.2500/0.5000 (3000 it) NOT CONVERGED, "
                    "k_tau=0.3 1.2500/0.5000 (125 it)")
    with h5py.File(tmp_path / "out" / "task_base.h5", "a") as f:
        f["k_tau=0.02/convergence"].attrs["stopped"] = "stalled"
    line = task_summary(spec, str(tmp_path), {"load.k2a": 1.0})
    assert "k_tau=0.02 1.2500/0.5000 (3000 it) NOT CONVERGED (stalled), k_tau=0.3" in line
