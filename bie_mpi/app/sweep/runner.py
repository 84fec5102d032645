"""The local runner: every unfinished task as `mpirun -n R python -m bie_mpi.sweep task`, N at a time."""
import os
import subprocess
import sys
import tempfile
import time

from .spec import SweepError, task_path, tasks


def run_all(spec_path, spec, folder, jobs, ranks, only):
    """Local runner: every unfinished task as `mpirun -n R python -m bie_mpi.sweep task`, N at a time."""
    todo = [t for t, _ in tasks(spec) if (only is None or t in only) and not os.path.exists(task_path(spec, folder, t))]
    print(f"bie_mpi.sweep: {len(tasks(spec))} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s)", flush=True)
    running, failed, t0 = [], [], time.perf_counter()
    mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
    while todo or running:
        while todo and len(running) < jobs:
            t = todo.pop(0)
            cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path, str(t)]
            errf = tempfile.TemporaryFile(mode="w+")
            running.append((t, subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=errf, text=True), errf))
        time.sleep(0.2)
        for t, proc, errf in list(running):
            if proc.poll() is not None:
                running.remove((t, proc, errf))
                errf.seek(0)
                err = errf.read()
                errf.close()
                if proc.returncode:
                    failed.append(t)
                    # the task's own message, not mpirun's trailing banner of dashes
                    lines = [x for x in err.splitlines() if x.strip() and not x.startswith("---")]
                    ours = [x for x in lines if x.startswith("bie_mpi")]
                    print(f"bie_mpi.sweep: task {t} failed (exit {proc.returncode}): "
                          f"{(ours or lines or [''])[-1].strip()}", flush=True)
                else:
                    print(f"bie_mpi.sweep: task {t} done ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 1 if failed else 0


def parse_ids(text, n):
    ids = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            ids.update(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            raise SweepError(f"--tasks {text!r}: must be ids and ranges, e.g. 0-9,12") from None
    return sorted(i for i in ids if 0 <= i < n)
