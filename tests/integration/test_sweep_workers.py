"""Sweep workers (`sweep task SPEC IDS`, app.sweep.cli): one MPI start-up over several tasks gives the
task files of the tasks run one by one, each task between its start/end lines; and in `sweep run` a
worker that dies in a task costs that task only (the injected-fault hook, stage "task")."""
import concurrent.futures

import h5py
import numpy as np

from mpi_util import mpirun_executable, python_executable, run_command
from sweep_runs import N_TASKS, SWEEP_TIMEOUT, TASK_NAMES, needs_complex, ok, run_sweep, sweep_env, task_files, write_spec

pytestmark = needs_complex

MARK = "@bie_mpi.sweep.task"
# Two one-rank mpiruns at once must not both bind to core 0 (app.sweep.runner.worker_env does the same).
UNBOUND = {"OMPI_MCA_hwloc_base_binding_policy": "none"}
# Attributes that record when and how long, not what (they differ between any two runs), and the
# dimension scales' object references (file addresses).
CLOCK = {"seconds", "setup_seconds", "created", "hostname", "wall_seconds", "DIMENSION_LIST", "REFERENCE_LIST"}


def _task(spec, ids, ranks=1, feed=None, env=()):
    """`sweep task SPEC IDS` under mpirun; with feed (text), `--feed` with it on the standard input."""
    cmd = [mpirun_executable() or "mpirun", "-n", str(ranks), python_executable(), "-m", "bie_mpi.sweep", "task",
           str(spec), ids] + ([] if feed is None else ["--feed"])
    return run_command(cmd, env=dict(sweep_env(), **dict(env)), timeout=SWEEP_TIMEOUT, cwd=spec.parent, input=feed)


def _content(path):
    """Every dataset and every attribute but the clock's, by name."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for k, v in obj.attrs.items():
                if k not in CLOCK:
                    out[f"{name}@{k}"] = v
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
        for k, v in f.attrs.items():
            if k not in CLOCK:
                out[f"@{k}"] = v
    return out


def test_one_worker_writes_the_files_of_tasks_run_alone(tmp_path):
    spec_w, spec_1 = write_spec(tmp_path / "worker"), write_spec(tmp_path / "alone")
    res = ok(_task(spec_w, f"0-{N_TASKS - 1}"))
    marks = [line[line.index(MARK):].split()[1:] for line in res.stdout.splitlines() if MARK in line]
    assert marks == [m for t in range(N_TASKS) for m in ([str(t), "start"], [str(t), "end", "0"])], res.stdout
    # each task alone (its own MPI start-up, one rank), two at a time on the two cores; unbound, or both
    # mpiruns would bind their rank to core 0 (app.sweep.runner.worker_env does the same for --jobs 2)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for res in pool.map(lambda t: _task(spec_1, str(t), env=UNBOUND), range(N_TASKS)):
            ok(res)
    files_w, files_1 = task_files(spec_w.parent), task_files(spec_1.parent)
    assert [p.name for p in files_w] == [p.name for p in files_1] == sorted(f"{n}.h5" for n in TASK_NAMES)
    for a, b in zip(files_w, files_1):
        ca, cb = _content(a), _content(b)
        assert sorted(ca) == sorted(cb), a.name
        for k in ca:
            if k.endswith("@provenance") or "version" in k:
                continue
            assert np.array_equal(np.asarray(ca[k]), np.asarray(cb[k])), (a.name, k)   # the same operations: equal


def test_a_fed_worker_on_two_ranks_runs_the_ids_of_its_input_in_their_order(tmp_path):
    """--feed: rank 0 reads the ids (mpirun forwards the input to it) and both ranks run them, in the order
    given, until the end of input; the files are those of the same tasks given on the command line."""
    spec_f, spec_1 = write_spec(tmp_path / "fed"), write_spec(tmp_path / "alone")
    res = ok(_task(spec_f, f"0-{N_TASKS - 1}", ranks=2, feed="3\n0\n"))
    marks = [line[line.index(MARK):].split()[1:] for line in res.stdout.splitlines() if MARK in line]
    assert marks == [["3", "start"], ["3", "end", "0"], ["0", "start"], ["0", "end", "0"]], res.stdout
    ok(_task(spec_1, "0,3", ranks=2))
    files_f, files_1 = task_files(spec_f.parent), task_files(spec_1.parent)
    assert [p.name for p in files_f] == [p.name for p in files_1] == sorted(f"{TASK_NAMES[t]}.h5" for t in (0, 3))
    for a, b in zip(files_f, files_1):
        ca, cb = _content(a), _content(b)
        assert sorted(ca) == sorted(cb), a.name
        for k in ca:
            if not (k.endswith("@provenance") or "version" in k):
                assert np.array_equal(np.asarray(ca[k]), np.asarray(cb[k])), (a.name, k)


def test_a_fed_id_outside_the_workers_ids_is_one_line_exit_2(tmp_path):
    """An id not among IDS (or not an id) stops the worker on both ranks alike: one line, exit 2, no hang,
    and the task given before it done."""
    spec = write_spec(tmp_path)
    res = _task(spec, "0-1", ranks=2, feed="1\n2\n0\n")
    assert res.returncode == 2, res.stdout + res.stderr
    # (a worker's error lines go to its one output stream, stdout: app.sweep.cli._task)
    errors = [x for x in res.stdout.splitlines() if "error" in x]
    assert errors == ["bie_mpi.sweep: error: task --feed: '2' is not one of the ids 0-1"], res.stdout
    assert [p.name for p in task_files(tmp_path)] == [f"{TASK_NAMES[1]}.h5"]


def test_ids_out_of_range_are_one_line_exit_2(tmp_path):
    res = _task(write_spec(tmp_path), f"1,{N_TASKS}")
    assert res.returncode == 2
    assert f"bie_mpi.sweep: error: task {N_TASKS}: must be in 0..{N_TASKS - 1}" in res.stderr, res.stderr
    assert not task_files(tmp_path)


def test_a_worker_dying_in_a_task_costs_only_that_task(tmp_path):
    spec = write_spec(tmp_path)
    env = dict(sweep_env(), BIE_MPI_FAULT_RANK="0", BIE_MPI_FAULT_STAGE="task", BIE_MPI_FAULT_TASK="1")
    res = run_command([python_executable(), "-m", "bie_mpi.sweep", "run", str(spec), "--jobs", "1", "--ranks", "1"],
                      env=env, timeout=SWEEP_TIMEOUT, cwd=tmp_path)
    assert res.returncode == 1, res.stdout + res.stderr
    lines = [x for x in res.stdout.splitlines() if "] task " in x]
    assert len(lines) == N_TASKS, res.stdout
    assert [x for x in lines if "failed" in x] == [x for x in lines if "] task 1 failed (exit 1," in x], res.stdout
    assert "injected fault" in next(x for x in lines if "task 1 failed" in x)
    names = [p.name for p in task_files(tmp_path)]
    assert names == sorted(f"{n}.h5" for i, n in enumerate(TASK_NAMES) if i != 1), names
    assert "injected fault" in (tmp_path / "out" / f"{TASK_NAMES[1]}.log").read_text()
    res = ok(run_sweep("run", spec, "--jobs", "1", "--ranks", "1", cwd=tmp_path, timeout=SWEEP_TIMEOUT))
    assert f"{N_TASKS} tasks, 1 to run" in res.stdout                      # the rerun does the failed one only
