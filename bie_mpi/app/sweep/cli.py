"""Parameter sweeps from the command line (`python -m bie_mpi.sweep`).

The spec's keys: app.sweep.spec (and jobs/seed_figs.yaml).

Commands: `list SPEC [--dry-run | --count]`, `task SPEC IDS [--feed]` (under mpirun: one task, or a worker
that runs several, e.g. 0-9,12, in one MPI start-up, each between `MARK start`/`MARK end RC` lines; with
--feed the ids it is given one a line on its input, each one of IDS),
`run SPEC [--jobs N] [--ranks R] [--tasks IDS]` (local runner), `merge SPEC OUT.h5`.
"""
import argparse
import os
import shlex
import sys

from ...runtime import faults, logs, signals
from .estimate import START, estimate
from .merge import merge
from .runner import parse_ids, run_all
from .spec import FRICTION_KEY, MARK, SweepError, check_spec, expand_ids, id_ranges, spec_case
from .status import task_state


def _positive(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 4096:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number in 1..4096")
    return value


def _parser():
    p = argparse.ArgumentParser(prog="python -m bie_mpi.sweep", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("list", help="print the tasks (with --dry-run: memory and time estimates)")
    a.add_argument("spec")
    a.add_argument("--dry-run", action="store_true")
    a.add_argument("--count", action="store_true", help="print only the number of tasks (for sbatch --array)")
    a = sub.add_parser("task", help="run tasks (under mpirun), e.g. 7 or 0-9,12; each skipped when its file "
                                    "is up to date")
    a.add_argument("spec")
    a.add_argument("ids")
    a.add_argument("--force", action="store_true", help="recompute even when the file is up to date")
    a.add_argument("--feed", action="store_true", help="run the ids read one a line from standard input, each "
                                                        "one of IDS, until its end (the local runner's workers)")
    a = sub.add_parser("run", help="local runner: every task not up to date (missing, stale, unreadable)")
    a.add_argument("spec")
    a.add_argument("--jobs", type=_positive, default=1, help="tasks at a time, >= 1")
    a.add_argument("--ranks", type=_positive, default=2, help="MPI ranks per task, >= 1")
    a.add_argument("--tasks", help="only these ids, e.g. 0-9,12")
    a.add_argument("--force", action="store_true", help="recompute the selected tasks even when up to date")
    a = sub.add_parser("merge", help="gather the task files into one file of curves")
    a.add_argument("spec")
    a.add_argument("out")
    a.add_argument("--overwrite", action="store_true", help="replace an existing merged file")
    return p


def _error(msg):
    print(f"bie_mpi.sweep: error: {msg}", file=sys.stderr, flush=True)


def _list(args, spec, base, folder, todo):
    if args.count:
        print(len(todo))
        return 0
    frictions = spec[FRICTION_KEY]
    first = next((f for f in frictions if f is not None), None)
    total_s = 0.0
    for t, params in todo:
        line = f"{t:4d} " + " ".join(f"{k}={v}" for k, v in params.items()) + f"  friction {frictions}"
        if args.dry_run:
            mem, sec, n = estimate(spec_case(spec, base, params, first), frictions)
            total_s += sec
            line += f"  N={n}  ~{mem / 2 ** 30:.2f} GiB/rank  ~{sec:.0f} s on 2 ranks"
        state, why = task_state(spec, base, folder, params)
        print(line + {"done": "  [done]", "missing": ""}.get(state, f"  [{state}: {why}]"))
    if args.dry_run:   # one worker (`run --jobs 1`) starts once: the other tasks do not pay the start-up
        total_s -= START * max(0, len(todo) - 1)
        print(f"{len(todo)} tasks, ~{total_s / 3600:.2f} h on 2 ranks in all (estimate, one worker: "
              f"each task alone ~{START:.1f} s more)")
    return 0


def task_ids(text, n):
    """The ids of `task`: numbers and ranges (e.g. 0-9,12), each in 0..n−1 (SweepError otherwise)."""
    ids = expand_ids(text, "task", "7 or 0-9,12")
    bad = [i for i in ids if not 0 <= i < n]
    if bad or not ids:
        raise SweepError(f"task {bad[0] if bad else text}: must be in 0..{n - 1}")
    return ids


def _task(args, spec, base, folder, todo, comm):
    """Run the tasks in order in this MPI job; 0 when all succeeded, 1 when one failed (the others still
    run), 128 + signal when stopped. The static rows of a mesh are kept from task to task (StaticRows)."""
    from .tasks import StaticRows
    ids = task_ids(args.ids, len(todo))
    # one ordered stream from here: mpirun forwards a rank's stderr apart from its stdout, so an error
    # line could overtake the MARK lines around it and land in another task's log
    sys.stdout.flush()
    os.dup2(sys.stdout.fileno(), sys.stderr.fileno())
    signals.install_signal_handlers()
    static, failed = StaticRows(), 0
    for task_id in (_fed(ids, comm) if args.feed else ids):
        if comm.rank == 0:
            print(f"{MARK} {task_id} start", flush=True)
        rc = _one_task(args, spec, base, folder, task_id, comm, static)
        if comm.rank == 0:
            print(f"{MARK} {task_id} end {rc}", flush=True)
        failed = failed or rc
    return 1 if failed else 0


def _fed(ids, comm):
    """The task ids read one a line from standard input on rank 0 (mpirun forwards its input there), each one
    of `ids` (SweepError on every rank otherwise), until the end of input."""
    while True:
        line = ""
        if comm.rank == 0:
            try:
                line = sys.stdin.readline()
            except signals.Interrupted as exc:
                _error(f"stopped by {exc} between tasks")
                if comm.size > 1:
                    comm.Abort(exc.exit_status)
                sys.exit(exc.exit_status)
        line = comm.bcast(line.strip(), root=0)
        if not line:
            return
        if not line.isdigit() or int(line) not in ids:
            raise SweepError(f"task --feed: {line!r} is not one of the ids {id_ranges(ids)}")
        yield int(line)


def _one_task(args, spec, base, folder, task_id, comm, static):
    from ...results.writer import OutputError
    from ...solvers.dense import SolveError
    from .tasks import run_task
    try:
        faults.inject(comm, stage="task", task=task_id)
        run_task(spec, base, folder, task_id, comm, force=args.force, static=static)
    except signals.Interrupted as exc:  # the temporary file is gone (writer) and the claim released (run_task)
        if comm.rank == 0:
            _error(f"task {task_id}: stopped by {exc}; no partial task file")
        if comm.size > 1:
            comm.Abort(exc.exit_status)
        sys.exit(exc.exit_status)
    except (OutputError, SolveError) as exc:  # raised on every rank alike
        if comm.rank == 0:
            _error(exc)
        return 1
    except Exception as exc:
        print(f"bie_mpi.sweep: error on rank {comm.rank}: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        if comm.size > 1:
            comm.Abort(1)
        sys.exit(1)
    return 0


def _checked(args):
    """(communicator or None, check_spec's verdict on every rank): rank 0 checks, all ranks follow."""
    comm = None
    if args.cmd == "task":
        from mpi4py import MPI
        comm = MPI.COMM_WORLD
    verdict = check_spec(args.spec) if comm is None or comm.rank == 0 else None
    if comm is not None:
        verdict = comm.bcast(verdict, root=0)
        verdict = _start_petsc(args, verdict)
    return comm, verdict


def _start_petsc(args, verdict):
    """PETSc initialised with the tasks' petsc_options (as the CLI does for a case file): one set for
    all the tasks of a worker (the runner groups tasks by their options). Returns the verdict, or a
    refusal when the tasks' options differ."""
    import petsc4py
    options = []
    if not isinstance(verdict, str):
        spec, base, _, todo = verdict
        first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
        try:
            ids = task_ids(args.ids, len(todo))
        except SweepError:
            ids = []                    # refused in _task, on every rank
        sets = {spec_case(spec, base, todo[i][1], first)["petsc_options"] for i in ids}
        if len(sets) > 1:
            return f"task {args.ids}: these tasks have different petsc_options; run them apart"
        options = shlex.split(next(iter(sets), ""))
    petsc4py.init([sys.argv[0]] + options)
    return verdict


def main(argv=None):
    args = _parser().parse_args(argv)
    logs.console()
    comm, verdict = _checked(args)
    if isinstance(verdict, str):
        if comm is None or comm.rank == 0:
            _error(verdict)
        return 2
    spec, base, folder, todo = verdict
    try:
        if args.cmd == "list":
            return _list(args, spec, base, folder, todo)
        if args.cmd == "run":
            only = None if args.tasks is None else set(parse_ids(args.tasks, len(todo)))
            return run_all(args.spec, spec, base, folder, args.jobs, args.ranks, only, force=args.force)
        if args.cmd == "merge":
            print(f"bie_mpi.sweep: wrote {merge(spec, base, folder, args.out, overwrite=args.overwrite)}")
            return 0
        return _task(args, spec, base, folder, todo, comm)
    except SweepError as exc:
        if comm is None or comm.rank == 0:
            _error(exc)
        return 2
