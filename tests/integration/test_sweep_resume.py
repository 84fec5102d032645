"""bie_mpi.sweep: list --dry-run, a local sweep killed midway and resumed (finished tasks kept, merged
result equal to an uninterrupted run), merge refusing mixed solver settings, one-line errors for bad
specs, and postprocess/figs3to6.py on the merged file."""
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

from mpi_util import REPO_ROOT, has_scalar, mpi_env, mpirun_executable, python_executable, run_command, skip_reason

pytestmark = pytest.mark.skipif(not has_scalar("complex"), reason=skip_reason("complex"))

PENNY = REPO_ROOT / "cases" / "penny.yaml"
FIGS = REPO_ROOT / "postprocess" / "figs3to6.py"
# A 4-task sweep (a/b = 1, 2; k2a = 0, 1; no contact, k_tau = 0.02, 0.3) on small meshes with 4 odd
# harmonics: ~3-6 s per task on one rank, ~15 s for the whole sweep here.
TINY = {
    "base": str(PENNY),
    "vary": {"crack.b": [1.0, 0.5], "load.k2a": [0.0, 1.0], "mesh.n_front": [96], "mesh.band_rings": [2],
             "solver.sif_rows": [2], "contact.harmonics": [4]},
    "friction": [None, 0.02, 0.3],
    "output": "out",
}
N_TASKS = 4
CMD_TIMEOUT = 120          # list / merge / figures: seconds at most
SWEEP_TIMEOUT = 300        # a whole local sweep (~15 s here)
FIRST_FILE_TIMEOUT = 120   # the first task file of the interrupted run (~3 s here)
ORPHAN_TIMEOUT = 15        # a rank of the killed task must be gone by then (< 1 s here)
# The same tasks on the same rank count are the same floating-point operations: equal to round-off.
MERGE_TOL = 1e-12
CURVE_DATA = ("k2a", "KII_over_static_beta0", "KIII_over_static_beta90")
LABELS = ("no_contact", "k_tau=0.02", "k_tau=0.3")


def _sweep(*args, cwd=REPO_ROOT, timeout=CMD_TIMEOUT):
    return run_command([python_executable(), "-m", "bie_mpi.sweep", *map(str, args)], env=_env(), timeout=timeout,
                       cwd=cwd)


def _env():
    return mpi_env("complex", {"BIE_MPIRUN": mpirun_executable() or "mpirun"})


def _ok(res):
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    return res


def _write_spec(folder, spec=None, **changes):
    folder.mkdir(parents=True, exist_ok=True)
    spec = dict(TINY if spec is None else spec, **changes)
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def _task_files(folder):
    return sorted((folder / "out").glob("task_*.h5"))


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
    spec_k, spec_u = _write_spec(root / "killed"), _write_spec(root / "whole")
    run = [python_executable(), "-m", "bie_mpi.sweep", "run"]
    opts = ["--jobs", "1", "--ranks", "1"]
    t0 = time.perf_counter()
    # The uninterrupted run goes alongside the interrupted one (one rank each, two cores).
    whole = subprocess.Popen(run + [str(spec_u)] + opts, env=_env(), cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    killed = subprocess.Popen(run + [str(spec_k)] + opts, env=_env(), cwd=REPO_ROOT, stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    escaped = []
    try:
        deadline = time.monotonic() + FIRST_FILE_TIMEOUT
        while not _task_files(spec_k.parent) and time.monotonic() < deadline and killed.poll() is None:
            time.sleep(0.05)
        assert _task_files(spec_k.parent), "the interrupted sweep wrote no task file in time"
        assert killed.poll() is None, "the sweep finished before it could be killed"
        os.killpg(killed.pid, signal.SIGKILL)          # runner, mpirun and the running task
        killed.wait(timeout=30)
        # mpirun's ranks live in their own process groups: they end when they lose mpirun (~1 s).
        deadline = time.monotonic() + ORPHAN_TIMEOUT
        while (escaped := _pids_of(spec_k)) and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in escaped:                            # our own children, by pid
            os.kill(pid, signal.SIGKILL)
        after_kill = {p.name: os.stat(p) for p in _task_files(spec_k.parent)}
        leftovers = sorted(p.name for p in (spec_k.parent / "out").iterdir())
        complete = {name: _complete(spec_k.parent / "out" / name) for name in after_kill}
        out_w, _ = whole.communicate(timeout=SWEEP_TIMEOUT)
        assert whole.returncode == 0, out_w
    finally:
        for proc in (whole, killed):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
    resume = _ok(_sweep("run", spec_k, *opts, timeout=SWEEP_TIMEOUT))
    print(f"kill-and-resume: {time.perf_counter() - t0:.1f} s; after the kill: {leftovers}")
    return dict(spec_k=spec_k, spec_u=spec_u, after_kill=after_kill, complete=complete, leftovers=leftovers,
                resume=resume, escaped=escaped)


@pytest.fixture(scope="module")
def merged(resumed):
    out_k = resumed["spec_k"].parent / "merged.h5"
    out_u = resumed["spec_u"].parent / "merged.h5"
    _ok(_sweep("merge", resumed["spec_k"], out_k))
    _ok(_sweep("merge", resumed["spec_u"], out_u))
    return out_k, out_u


def test_list_dry_run(tmp_path):
    spec = _write_spec(tmp_path)
    res = _ok(_sweep("list", spec, "--dry-run"))
    lines = res.stdout.strip().splitlines()
    rows = [x for x in lines if re.match(r"\s*\d+ ", x) and "tasks," not in x]
    assert len(rows) == N_TASKS, res.stdout
    for i, row in enumerate(rows):
        assert row.split()[0] == str(i)
        assert re.search(r"N=\d+\s+~[\d.]+ GiB/rank\s+~\d+ s on 2 ranks", row), row
        assert "crack.b=" in row and "load.k2a=" in row
    assert re.search(rf"^{N_TASKS} tasks, ~[\d.]+ h on 2 ranks in all", lines[-1]), lines[-1]
    assert not (tmp_path / "out").exists(), "a dry run must not compute anything"
    assert _ok(_sweep("list", spec, "--count")).stdout.strip() == str(N_TASKS)
    assert len(_ok(_sweep("list", spec)).stdout.strip().splitlines()) == N_TASKS


def test_killed_sweep_leaves_only_complete_files(resumed):
    assert not resumed["escaped"], f"task processes outlived the killed runner: {resumed['escaped']}"
    assert resumed["after_kill"], "no finished task before the kill"
    assert all(resumed["complete"].values()), f"incomplete file under a final name: {resumed['complete']}"
    names = resumed["leftovers"]
    finals = [n for n in names if re.fullmatch(r"task_\d{4}\.h5", n)]
    # Whatever else is there can only be a temporary of the killed task (never read, never merged).
    assert all(re.fullmatch(r"task_\d{4}\.h5\.tmp-\d+", n) for n in set(names) - set(finals)), names


def test_resume_skips_finished_tasks(resumed):
    done = len(resumed["after_kill"])
    assert f"{N_TASKS} tasks, {N_TASKS - done} to run" in resumed["resume"].stdout, resumed["resume"].stdout
    files = {p.name: os.stat(p) for p in _task_files(resumed["spec_k"].parent)}
    assert len(files) == N_TASKS
    for name, before in resumed["after_kill"].items():
        now = files[name]
        assert (now.st_ino, now.st_mtime_ns, now.st_size) == (before.st_ino, before.st_mtime_ns, before.st_size), \
            f"{name} was recomputed by the resumed run"
    res = _ok(_sweep("run", resumed["spec_k"], "--jobs", "1", "--ranks", "1"))   # all done: nothing to run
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
    spec = _write_spec(tmp_path)
    with h5py.File(tmp_path / "out" / "task_0001.h5", "r+") as f:   # as if run with another near_factor
        for lab in LABELS:
            case = yaml.safe_load(f[f"{lab}/sif"].attrs["case"])
            case["solver"]["near_factor"] = 2.0
            f[f"{lab}/sif"].attrs["case"] = yaml.safe_dump(case)
    out = tmp_path / "merged.h5"
    res = _sweep("merge", spec, out)
    assert res.returncode != 0
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in res.stderr, res.stderr
    assert "other settings" in err[0] and "near_factor" in err[0] and "task_0001.h5" in err[0], err[0]
    assert not out.exists()


@pytest.mark.parametrize("changes, needle", [
    ({"colour": "red"}, "unknown key 'colour'"),
    ({"vary": {"load.k2a": {"start": 1.0, "stop": 0.0, "step": 0.1}}}, "stop >= start"),
    ({"vary": {"load.k2a": {"start": 0.0, "stop": 1.0, "step": 0.0}}}, "step > 0"),
    ({"vary": {"load.k2a": {"start": 0.0, "stop": 1.0}}}, "must be a list or"),
    ({"vary": {"load.k2a": [0.0, 99.0]}}, "load.k2a"),
    ({"vary": {"load.omega": [1.0]}}, "load.omega"),
    ({"friction": 0.3}, "friction"),
    ({"base": "no_such_case.yaml"}, "not found"),
])
def test_bad_spec_one_line_exit_2(tmp_path, changes, needle):
    spec = _write_spec(tmp_path, **changes)
    for cmd in (["list"], ["run"], ["merge", "x.h5"]):
        res = _sweep(cmd[0], spec, *cmd[1:], cwd=tmp_path)
        err = res.stderr.strip().splitlines()
        assert res.returncode == 2, f"{cmd}: exit {res.returncode}\n{res.stderr}"
        assert len(err) == 1 and needle in err[0] and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "x.h5").exists()


def test_figs3to6(merged, tmp_path):
    out = tmp_path / "figs"
    res = _ok(run_command([python_executable(), FIGS, merged[0], "--out", out], env=_env(), timeout=CMD_TIMEOUT,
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
    task = _task_files(merged[0].parent)[0]
    bad = run_command([python_executable(), FIGS, task, "--out", tmp_path / "bad"], env=_env(), timeout=CMD_TIMEOUT,
                      cwd=REPO_ROOT)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "no /curves" in bad.stderr and "Traceback" not in bad.stderr, bad.stderr
    assert not (tmp_path / "bad").exists()


# Same matrices, same LU: a task and the one-case run of its settings agree to round-off (measured:
# identical here); 1e-9 of max|K| leaves room for a different BLAS reduction order only.
TASK_VS_CASE_TOL = 1e-9


def test_two_mesh_task_equals_the_case_run(tmp_path):
    """mesh.richardson_n_front in a no-contact sweep: the task's SIFs are extrapolated from both
    meshes exactly as one case run of the same settings does it."""
    spec = dict(TINY, vary={"crack.b": [1.0], "load.k2a": [1.0], "mesh.n_front": [96], "mesh.band_rings": [2],
                            "solver.sif_rows": [2], "contact.harmonics": [4], "mesh.richardson_n_front": [64]},
                friction=[None])
    path = _write_spec(tmp_path, spec)
    _ok(_sweep("run", path, "--jobs", "1", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    (task,) = _task_files(tmp_path)
    with h5py.File(task, "r") as f:
        got = {lab: {k: f[f"{lab}/sif"][k][()] for k in f[f"{lab}/sif"]} for lab in ("no_contact",)}
        attrs = {lab: dict(f[f"{lab}/sif"].attrs) for lab in ("no_contact",)}
    assert attrs["no_contact"]["richardson_n_front"] == 64 and "KII_mesh" in got["no_contact"]
    for lab, keys in (("no_contact", ("KII", "KIII")),):
        case = tmp_path / f"{lab}.yaml"
        text = attrs[lab]["case"]
        case.write_text(text if isinstance(text, str) else text.decode())
        out = tmp_path / f"{lab}.h5"
        _ok(run_command([python_executable(), "-m", "bie_mpi", str(case), "--set", f"output.path={out}"],
                        env=_env(), timeout=CMD_TIMEOUT, cwd=tmp_path))
        with h5py.File(out, "r") as f:
            for k in keys:
                want = f["sif"][k][()]
                assert np.abs(got[lab][k] - want).max() <= TASK_VS_CASE_TOL * np.abs(want).max(), (lab, k)


@pytest.mark.parametrize("spec", sorted(p.name for p in (REPO_ROOT / "jobs").glob("*.yaml")))
def test_shipped_specs_list(spec):
    """Every sweep spec in jobs/ resolves: every task's case validates and its mesh builds (--dry-run)."""
    res = _ok(_sweep("list", REPO_ROOT / "jobs" / spec, "--dry-run"))
    count = int(re.search(r"^(\d+) tasks", res.stdout.splitlines()[-1]).group(1))
    assert count > 0 and len([ln for ln in res.stdout.splitlines() if "friction" in ln]) == count


def test_no_contact_curve_on_friction_factorisations_resolves_auto_as_contact():
    """In a sweep with friction values the no-contact curve is solved on the friction task's mesh and
    factorisation of H_1: `auto` then means one mesh (as with contact), so that its recorded case is
    what was solved and merge finds one solver setting; a no-contact-only sweep gets the two meshes."""
    from bie_mpi import config as casemod
    from bie_mpi import sweep
    base = yaml.safe_load(PENNY.read_text())
    shared = sweep.task_case(base, {}, None, [None, 0.3])
    alone = sweep.task_case(base, {}, None, [None])
    with_friction = sweep.task_case(base, {}, 0.3, [None, 0.3])
    assert (shared["mesh"]["richardson_n_front"], shared["solver"]["sif_rows"]) == (0, 4)
    assert (alone["mesh"]["richardson_n_front"], alone["solver"]["sif_rows"]) == (176, 2)
    core = [sweep.settings_signature(casemod.dump(c), core=True) for c in (shared, with_friction)]
    assert core[0] == core[1]
