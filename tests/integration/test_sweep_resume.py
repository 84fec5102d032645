"""bie_mpi.sweep run: a local sweep killed midway and resumed (finished tasks kept, merged result equal
to an uninterrupted run), merge refusing mixed solver settings, and postprocess/figs3to6.py on the
merged file (the same module-scoped sweeps serve all of them)."""
import os
import re
import shutil
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest
import yaml

from mpi_util import REPO_ROOT, python_executable, run_command
from sweep_runs import (CMD_TIMEOUT, FIGS, N_TASKS, SWEEP_TIMEOUT, TASK_NAMES, needs_complex, ok, run_sweep,
                        sweep_env, task_files, write_spec)

pytestmark = needs_complex

FIRST_FILE_TIMEOUT = 120   # the first task file of the interrupted run (~3 s here)
ORPHAN_TIMEOUT = 15        # a rank of the killed task must be gone by then (< 1 s here)
# The same tasks on the same rank count are the same floating-point operations: equal to round-off.
MERGE_TOL = 1e-12
CURVE_DATA = ("k2a", "KII_over_static_beta0", "KIII_over_static_beta90")
LABELS = ("no_contact", "k_tau=0.02", "k_tau=0.3")


def _complete(path):
    """A task file under its final name is a whole HDF5 file with every friction value's results."""
    with h5py.File(path, "r") as f:
        return all(f"{lab}/sif" in f and "KII_max_over_static_beta0" in f[f"{lab}/sif"].attrs for lab in LABELS)


def _curves(path):
    with h5py.File(path, "r") as f:
        out = {}
        f["curves"].visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset)
                               and name.rsplit("/", 1)[-1] in CURVE_DATA + ("task",) else None)
        return out


def _pids_of(spec):
    """PIDs of processes still running tasks of this spec (the runner's children), if any escaped the kill."""
    res = subprocess.run(["pgrep", "-f", f"bie_mpi.sweep task {spec}"], capture_output=True, text=True, timeout=30)
    return [int(p) for p in res.stdout.split()]


@pytest.fixture(scope="module")
def resumed(tmp_path_factory):
    """One sweep killed after its first task file and resumed; the same sweep uninterrupted elsewhere."""
    root = tmp_path_factory.mktemp("sweep")
    spec_k, spec_u = write_spec(root / "killed"), write_spec(root / "whole")
    run = [python_executable(), "-m", "bie_mpi.sweep", "run"]
    opts = ["--jobs", "1", "--ranks", "1"]
    t0 = time.perf_counter()
    # The uninterrupted run goes alongside the interrupted one (one rank each, two cores): unbound, or both
    # one-rank mpiruns (--jobs 1: the runner leaves OpenMPI's binding on) would bind their rank to core 0.
    env = dict(sweep_env(), OMPI_MCA_hwloc_base_binding_policy="none")
    whole = subprocess.Popen(run + [str(spec_u)] + opts, env=env, cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    killed = subprocess.Popen(run + [str(spec_k)] + opts, env=env, cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    escaped = []
    try:
        deadline = time.monotonic() + FIRST_FILE_TIMEOUT
        while not task_files(spec_k.parent) and time.monotonic() < deadline and killed.poll() is None:
            time.sleep(0.05)
        assert task_files(spec_k.parent), "the interrupted sweep wrote no task file in time"
        assert killed.poll() is None, "the sweep finished before it could be killed"
        os.killpg(killed.pid, signal.SIGKILL)          # runner, mpirun and the running task
        killed.wait(timeout=30)
        # mpirun's ranks live in their own process groups: they end when they lose mpirun (~1 s).
        deadline = time.monotonic() + ORPHAN_TIMEOUT
        while (escaped := _pids_of(spec_k)) and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in escaped:                            # our own children, by pid
            os.kill(pid, signal.SIGKILL)
        after_kill = {p.name: os.stat(p) for p in task_files(spec_k.parent)}
        leftovers = sorted(p.name for p in (spec_k.parent / "out").iterdir())
        complete = {name: _complete(spec_k.parent / "out" / name) for name in after_kill}
        out_w, _ = whole.communicate(timeout=SWEEP_TIMEOUT)
        assert whole.returncode == 0, out_w
    finally:
        for proc in (whole, killed):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
    resume = ok(run_sweep("run", spec_k, *opts, timeout=SWEEP_TIMEOUT))
    print(f"kill-and-resume: {time.perf_counter() - t0:.1f} s; after the kill: {leftovers}")
    return dict(spec_k=spec_k, spec_u=spec_u, after_kill=after_kill, complete=complete, leftovers=leftovers,
                resume=resume, escaped=escaped)


@pytest.fixture(scope="module")
def merged(resumed):
    out_k = resumed["spec_k"].parent / "merged.h5"
    out_u = resumed["spec_u"].parent / "merged.h5"
    ok(run_sweep("merge", resumed["spec_k"], out_k))
    ok(run_sweep("merge", resumed["spec_u"], out_u))
    return out_k, out_u


def test_killed_sweep_leaves_only_complete_files(resumed):
    assert not resumed["escaped"], f"task processes outlived the killed runner: {resumed['escaped']}"
    assert resumed["after_kill"], "no finished task before the kill"
    assert all(resumed["complete"].values()), f"incomplete file under a final name: {resumed['complete']}"
    names = resumed["leftovers"]
    finals = [n for n in names if n in {f"{t}.h5" for t in TASK_NAMES}]
    logs = [n for n in names if n in {f"{t}.log" for t in TASK_NAMES}]   # each started task's log
    assert sorted(finals) == sorted(resumed["after_kill"]), names
    # Whatever else is there can only be the temporary or the lock (path.lock, a dead PID's: taken
    # over later) of the one killed task: never read, never merged.
    rest = set(names) - set(finals) - set(logs)
    leftover = [re.fullmatch(r"(task_\S+)\.h5\.(?:tmp-\d+|lock)", n) for n in sorted(rest)]
    assert all(leftover), names
    killed = {m.group(1) for m in leftover}
    assert len(killed) <= 1 and killed <= set(TASK_NAMES) - {n[:-3] for n in finals}, names


def test_resume_skips_finished_tasks(resumed):
    done = len(resumed["after_kill"])
    assert f"{N_TASKS} tasks, {N_TASKS - done} to run" in resumed["resume"].stdout, resumed["resume"].stdout
    files = {p.name: os.stat(p) for p in task_files(resumed["spec_k"].parent)}
    assert len(files) == N_TASKS
    for name, before in resumed["after_kill"].items():
        now = files[name]
        assert (now.st_ino, now.st_mtime_ns, now.st_size) == (before.st_ino, before.st_mtime_ns, before.st_size), \
            f"{name} was recomputed by the resumed run"
    res = ok(run_sweep("run", resumed["spec_k"], "--jobs", "1", "--ranks", "1"))   # all done: nothing to run
    assert f"{N_TASKS} tasks, 0 to run" in res.stdout


def test_merged_equals_uninterrupted(merged):
    a, b = (_curves(p) for p in merged)
    assert sorted(a) == sorted(b)
    assert len(a) == 2 * len(LABELS) * (len(CURVE_DATA) + 1), sorted(a)
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=MERGE_TOL, err_msg=name)
    assert list(a["a_over_b=1/no_contact/k2a"]) == [0.0, 1.0]
    with h5py.File(merged[0], "r") as f:
        assert "near_factor" in f.attrs["settings"]
        assert f["curves/a_over_b=2/k_tau=0.3"].attrs["b_over_a"] == pytest.approx(0.5)


def test_merge_refuses_other_solver_settings(resumed, tmp_path):
    src = resumed["spec_u"].parent
    shutil.copytree(src / "out", tmp_path / "out")
    spec = write_spec(tmp_path)
    task1 = f"{TASK_NAMES[1]}.h5"
    with h5py.File(tmp_path / "out" / task1, "r+") as f:   # as if run with another near_factor
        for lab in LABELS:
            case = yaml.safe_load(f[f"{lab}/sif"].attrs["case"])
            case["solver"]["near_factor"] = 2.0
            f[f"{lab}/sif"].attrs["case"] = yaml.safe_dump(case)
    out = tmp_path / "merged.h5"
    res = run_sweep("merge", spec, out)
    assert res.returncode != 0
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in res.stderr, res.stderr
    # the task computed with other settings is stale: named, with its file and the differing key
    assert "task 1 is stale" in err[0] and task1 in err[0], err[0]
    assert "solver.near_factor: recorded 2.0, the spec asks 3.0" in err[0], err[0]
    assert not out.exists()


def test_figs3to6(merged, tmp_path):
    out = tmp_path / "figs"
    res = ok(run_command([python_executable(), FIGS, merged[0], "--out", out], env=sweep_env(), timeout=CMD_TIMEOUT,
                          cwd=REPO_ROOT))
    stems = ["fig3_KII_ab1", "fig4_KIII_ab1", "fig5_KII_ab2", "fig6_KIII_ab2"]
    for stem in stems:
        for ext in ("png", "pdf"):
            path = out / f"{stem}.{ext}"
            assert path.is_file() and str(path) in res.stdout, res.stdout
            # a drawn figure with three curves is tens of kB; an empty one a few kB; "small": < 200 kB
            assert 10_000 < path.stat().st_size < 200_000, (path, path.stat().st_size)
    import matplotlib.image
    assert matplotlib.image.imread(out / "fig3_KII_ab1.png").shape[:2] == (432, 600)   # 5 x 3.6 in at 120 dpi
    # A file without /curves (a task file) is refused with one line.
    task = task_files(merged[0].parent)[0]
    bad = run_command([python_executable(), FIGS, task, "--out", tmp_path / "bad"], env=sweep_env(), timeout=CMD_TIMEOUT,
                      cwd=REPO_ROOT)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "no /curves" in bad.stderr and "Traceback" not in bad.stderr, bad.stderr
    assert not (tmp_path / "bad").exists()
