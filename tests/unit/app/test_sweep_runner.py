"""app.sweep.runner in process: the worker's output cut into the tasks' logs at its start/end lines, a
failed task's late stderr line (forwarded apart from stdout) kept in its log before its summary, and a
worker that dies in a task failing that task only; the tasks dealt to the workers by their estimated cost."""
from pathlib import Path

from bie_mpi.app.sweep.runner import Worker, chunks_by_cost, handle_output
from bie_mpi.app.sweep.spec import MARK


class _Proc:
    def __init__(self, rc):
        self.rc = rc

    def wait(self):
        return self.rc


def _worker(tmp_path, ids, rc):
    """A Worker as the runner holds one, without its process (the lines are fed by hand)."""
    w = Worker.__new__(Worker)
    w.params = {t: {} for t in ids}
    w.left, w.current, w.log, w.pending, w.closing = list(ids), None, None, [], None
    w.proc = _Proc(rc)
    w.log_path = lambda t: str(tmp_path / f"{t}.log")
    return w


def _feed(w, lines):
    """(finished calls as (task, rc, the task's log when it was reported), the chunks given back)."""
    calls, workers, chunks = [], [w], []

    def finished(task_id, wall, rc, worker):
        calls.append((task_id, rc, open(worker.log_path(task_id)).read()))

    for line in lines:
        handle_output(w, line, workers, chunks, finished)
    return calls, chunks


def test_a_failed_tasks_late_error_line_is_in_its_log_and_summary(tmp_path):
    w = _worker(tmp_path, [0, 1], rc=1)
    calls, chunks = _feed(w, [f"{MARK} 0 start\n", "bie_mpi: working\n", f"{MARK} 0 end 1\n",
                              "bie_mpi.sweep: error: late\n", f"{MARK} 1 start\n", "bie_mpi: two\n",
                              f"\x1b[0m{MARK} 1 end 0\n", None])
    assert calls == [(0, 1, "bie_mpi: working\nbie_mpi.sweep: error: late\n"), (1, 0, "bie_mpi: two\n")]
    assert chunks == [] and w.left == []


def test_a_worker_dying_in_a_task_fails_it_and_gives_back_the_rest(tmp_path):
    w = _worker(tmp_path, [3, 4, 5], rc=137)
    calls, chunks = _feed(w, [f"{MARK} 3 start\n", f"{MARK} 3 end 0\n", f"{MARK} 4 start\n", "killed\n", None])
    assert calls == [(3, 0, ""), (4, 137, "killed\n")]
    assert chunks == [[(5, {})]]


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


def test_tasks_are_dealt_longest_first_to_the_least_loaded_worker():
    """Greedy LPT on the estimates: every task once, each worker's in task order, the loads within the
    longest task of each other; round-robin would give 10 + 1 + 1 against 9 + 1 here."""
    from bie_mpi.app.sweep.spec import check_spec
    spec, base, _, todo = check_spec(str(Path(__file__).parents[3] / "jobs" / "seed_figs.yaml"))
    todo = todo[:5]
    seconds = dict(zip([t for t, _ in todo], [10.0, 9.0, 1.0, 1.0, 1.0]))
    chunks = chunks_by_cost(spec, base, todo, 2, seconds)
    assert sorted(t for c in chunks for t, _ in c) == [t for t, _ in todo]
    assert all([t for t, _ in c] == sorted(t for t, _ in c) for c in chunks)
    loads = sorted(sum(seconds[t] for t, _ in c) for c in chunks)
    assert loads == [11.0, 11.0]
    assert len(chunks_by_cost(spec, base, todo[:1], 4, seconds)) == 1
