"""Sweeps (issue 17, "No silent wrong results"): specs refused before any task runs (one line, exit 2, fast:
duplicate keys, aliases, unbounded ranges, --jobs 0, friction without a pressure, vary of kτ or the
output, a task the shared factorisations cannot serve); the spec's contact pressure reaching the
tasks (the same SIFs as the CLI on the task's recorded case); extra varied keys as curve levels; and
SIGTERM to `sweep run` stopping every task it started."""
import concurrent.futures
import os
import signal
import subprocess
import time

import h5py
import pytest
import yaml

from mpi_util import REPO_ROOT, python_executable, run_mpi
from reliability_runs import proc_state
from silent_runs import (FAST, TINY_VARY, merged_curves, own_lines, run_sweep_cmd, sweep_case_names, sweep_cases,
                         sweep_env, usage_and_error)
from sweep_runs import SWEEP_TIMEOUT, needs_complex, ok, run_sweep, task_files, write_spec

pytestmark = needs_complex

PENNY = str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml")
# A task and the one-case run of its resolved case: the same matrices and LU on one rank (measured:
# identical); 1e-10 relative, as asked.
SIF_RTOL = 1e-10
SIF_KEYS = ("KII_max_over_static_beta0", "KIII_max_over_static_beta90")
# The pressure test's mesh: TINY_VARY on n_front 64 (penny: the 2-ring band fits; 44 % of the unknowns
# of 96). q_n = 2 against the old default q_n = 1 at kτ = 0.3 moves |K|/K_st by measured −37 % / −40 %
# (K_II / K_III; −39 % / −42 % on 96), far beyond the 5 % the test asks.
PRESSURE_VARY = {**TINY_VARY, "mesh.n_front": [64]}
# Two one-rank mpiruns at once must not both bind to core 0 (app.sweep.runner.worker_env does the same).
UNBOUND = {"OMPI_MCA_hwloc_base_binding_policy": "none"}
STOP_TIMEOUT = 30          # `sweep run` must be gone this long after SIGTERM (runner.STOP_GRACE is 5 s)
ORPHAN_TIMEOUT = 15        # and every task process (mpirun and its ranks) by then


@pytest.mark.parametrize("name", sweep_case_names())
def test_spec_refused_before_any_task(tmp_path, name):
    argv, status, fragment, _what, fast = sweep_cases(tmp_path)[name]
    res, took = run_sweep_cmd(argv, cwd=tmp_path)
    usage, lines = usage_and_error(res)
    assert res.returncode == status, f"exit {res.returncode}\n{res.stderr}"
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in res.stderr, res.stderr
    # argparse's refusals (--jobs 0) come after its usage lines; everything else is the one line alone
    assert lines[0].startswith("python -m bie_mpi.sweep run: error: ") if usage else \
        lines[0].startswith("bie_mpi.sweep: error: "), res.stderr
    assert took < FAST, took
    assert not [p for p in tmp_path.rglob("*") if p.suffix in (".h5", ".log")], "nothing may run"


def test_contact_pressure_of_the_spec_reaches_the_tasks(tmp_path):
    """contact: {normal_pressure: 2.0} with kτ = 0.3: the task records q_n = 2 and its SIFs are the CLI's on
    the recorded case (rel 1e-10), and those of kτ = 0.6 at q_n = 1 (the same g = kτ q_n/τ), not of
    kτ = 0.3 at q_n = 1 (the old silent default)."""
    spec = {"base": PENNY, "vary": {"load.k2a": [1.0], **PRESSURE_VARY}, "friction": [None, 0.3],
            "contact": {"normal_pressure": 2.0}, "output": "out"}
    ok(run_sweep("run", write_spec(tmp_path, spec), "--jobs", "1", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    (task,) = task_files(tmp_path)
    with h5py.File(task, "r") as f:
        got = {lab: ({k: f[f"{lab}/sif"].attrs[k] for k in SIF_KEYS}, f[f"{lab}/sif"].attrs["case"])
               for lab in ("no_contact", "k_tau=0.3")}
    recorded = yaml.safe_load(got["k_tau=0.3"][1])
    assert recorded["contact"]["normal_pressure"] == 2.0 and recorded["contact"]["friction"] == 0.3
    assert recorded["mesh"]["n_front"] == PRESSURE_VARY["mesh.n_front"][0]

    def cli(label, case_text, *sets):
        path = tmp_path / f"{label}.yaml"
        path.write_text(case_text)
        out = tmp_path / f"{label}.h5"
        res = run_mpi(1, [str(path), "--set", f"output.path={out}", *sets], timeout=SWEEP_TIMEOUT, cwd=tmp_path,
                      extra_env=UNBOUND)
        assert res.returncode == 0, res.stderr
        with h5py.File(out, "r") as f:
            return {k: f["sif"].attrs[k] for k in SIF_KEYS}

    # the four one-rank CLI runs, two at a time (two cores, unbound)
    runs = {lab: (lab, case_text) for lab, (_, case_text) in got.items()}
    runs["same_g"] = ("same_g", got["k_tau=0.3"][1], "--set", "contact.friction=0.6", "--set", "contact.normal_pressure=1.0")
    runs["old_default"] = ("old_default", got["k_tau=0.3"][1], "--set", "contact.normal_pressure=1.0")
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        futures = {name: pool.submit(cli, *argv) for name, argv in runs.items()}
        want = {name: fut.result() for name, fut in futures.items()}
    for lab, (sifs, _) in got.items():
        for k in SIF_KEYS:
            assert sifs[k] == pytest.approx(want[lab][k], rel=SIF_RTOL, abs=0), (lab, k)
    same_g, old = want["same_g"], want["old_default"]
    for k in SIF_KEYS:
        assert got["k_tau=0.3"][0][k] == pytest.approx(same_g[k], rel=SIF_RTOL, abs=0), k
        assert abs(got["k_tau=0.3"][0][k] / old[k] - 1) > 0.05, (k, old[k])


def test_extra_varied_key_is_a_curve_level(tmp_path):
    """solver.near_factor varied over two values (k2a = 1, no contact: ~2 s a task): two curves
    a_over_b=1/solver.near_factor=X/no_contact, each recording its case and how it differs from base_case."""
    spec = {"base": PENNY, "vary": {"load.k2a": [1.0], "solver.near_factor": [3.0, 2.5], "mesh.n_front": [64],
                                    "mesh.band_rings": [2], "solver.sif_rows": [2]},
            "friction": [None], "output": "out"}
    path = write_spec(tmp_path, spec)
    ok(run_sweep("run", path, "--jobs", "2", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    assert [p.name for p in task_files(tmp_path)] == ["task_solver.near_factor=2.5.h5", "task_solver.near_factor=3.0.h5"]
    ok(run_sweep("merge", path, tmp_path / "merged.h5"))
    curves = merged_curves(tmp_path / "merged.h5")
    assert sorted({n.rsplit("/", 1)[0] for n in curves}) == ["a_over_b=1/solver.near_factor=2.5/no_contact",
                                                               "a_over_b=1/solver.near_factor=3.0/no_contact"]
    with h5py.File(tmp_path / "merged.h5", "r") as f:
        assert yaml.safe_load(f.attrs["base_case"])["solver"]["near_factor"] == 3.0
        c25 = f["curves/a_over_b=1/solver.near_factor=2.5/no_contact"].attrs
        c30 = f["curves/a_over_b=1/solver.near_factor=3.0/no_contact"].attrs
        assert yaml.safe_load(c25["differs"]) == {"solver.near_factor": 2.5}
        assert yaml.safe_load(c30["differs"]) == {}
        assert yaml.safe_load(c25["case"])["solver"]["near_factor"] == 2.5
    k25, k30 = (curves[f"a_over_b=1/solver.near_factor={v}/no_contact/KII_over_static_beta0"][0] for v in ("2.5", "3.0"))
    assert k25 != k30                                          # two computations, not one copied


def test_petsc_options_of_the_base_case_apply_to_the_tasks(tmp_path):
    """A base case asking for an inexact solve: the task fails in one line like the CLI does (exit 1, no
    task file), rather than solving by LU under a recorded case that says otherwise."""
    text = (REPO_ROOT / "tests" / "cases" / "penny_constant.yaml").read_text()
    (tmp_path / "base.yaml").write_text(text.replace('petsc_options: ""', 'petsc_options: "-ksp_type gmres '
                                                     '-pc_type jacobi -ksp_rtol 1e-3"'))
    spec = {"base": "base.yaml", "vary": {"load.k2a": [1.0], **TINY_VARY}, "friction": [None],
            "output": "out"}
    res = run_sweep("run", write_spec(tmp_path, spec), "--jobs", "1", "--ranks", "1", timeout=SWEEP_TIMEOUT)
    assert res.returncode == 1 and "linear solve residual" in res.stdout, res.stdout
    assert not task_files(tmp_path)


def _task_pids(spec):
    """PIDs of processes running tasks of this spec (mpirun and its ranks), from /proc."""
    needle = f"bie_mpi.sweep\0task\0{spec}\0"
    pids = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline") as fh:
                if needle in fh.read():
                    pids.append(int(pid))
        except OSError:
            pass
    return pids


def test_sigterm_to_sweep_run_stops_its_tasks(tmp_path):
    """SIGTERM to the runner alone (its tasks are process groups of their own) while two tasks run: it
    stops them, says so in one line and exits 143; no task process survives, no task file appears."""
    spec = {"base": PENNY, "vary": {"load.k2a": [0.0, 1.0, 2.0, 3.0], "mesh.n_front": [320]},
            "friction": [None], "output": "out"}
    path = write_spec(tmp_path, spec)
    runner = subprocess.Popen([python_executable(), "-m", "bie_mpi.sweep", "run", str(path), "--jobs", "2",
                               "--ranks", "1"], env=sweep_env(), cwd=tmp_path, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    seen = []
    try:
        deadline = time.monotonic() + 60
        while len({p for p in _task_pids(path)}) < 4 and time.monotonic() < deadline and runner.poll() is None:
            time.sleep(0.1)                                     # 2 tasks: mpirun + 1 rank each
        seen = _task_pids(path)
        assert len(seen) >= 4 and runner.poll() is None, (seen, runner.poll())
        time.sleep(1.0)
        os.kill(runner.pid, signal.SIGTERM)
        t0 = time.monotonic()
        out, err = runner.communicate(timeout=STOP_TIMEOUT)
        stopped = time.monotonic() - t0
        deadline = time.monotonic() + ORPHAN_TIMEOUT
        while (left := _task_pids(path)) and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait()
        for pid in _task_pids(path):                            # our own leftovers, by pid
            os.kill(pid, signal.SIGKILL)
    assert not left, f"task processes outlived the runner: {left}"
    assert runner.returncode == 143, (runner.returncode, err)
    lines = own_lines(err)
    assert lines == ["bie_mpi.sweep: error: stopped by SIGTERM; 2 running task(s) stopped, 2 not started"], err
    assert stopped < STOP_TIMEOUT
    assert not task_files(tmp_path) and not list((tmp_path / "out").glob("*.tmp-*"))
    # a claim left behind names a dead process (a re-run takes it over): the task's ranks die of the
    # signal itself (the sweep task installs no handler), so their `finally: release` does not run
    for lock in (tmp_path / "out").glob("*.lock"):
        assert proc_state(int(lock.read_text())) in (None, "Z"), lock
