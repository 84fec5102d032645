"""bie_mpi.sweep list / run on single specs: list --dry-run, one-line errors for bad specs, the shipped
specs in jobs/, and a two-mesh task against the one-case run of its settings."""
import re

import h5py
import numpy as np
import pytest

from mpi_util import REPO_ROOT, python_executable, run_command
from sweep_runs import CMD_TIMEOUT, N_TASKS, SWEEP_TIMEOUT, TINY, needs_complex, ok, run_sweep, sweep_env, task_files, write_spec

pytestmark = needs_complex


def test_list_dry_run(tmp_path):
    spec = write_spec(tmp_path)
    res = ok(run_sweep("list", spec, "--dry-run"))
    lines = res.stdout.strip().splitlines()
    rows = [x for x in lines if re.match(r"\s*\d+ ", x) and "tasks," not in x]
    assert len(rows) == N_TASKS, res.stdout
    for i, row in enumerate(rows):
        assert row.split()[0] == str(i)
        assert re.search(r"N=\d+\s+~[\d.]+ GiB/rank\s+~\d+ s on 2 ranks", row), row
        assert "crack.b=" in row and "load.k2a=" in row
    assert re.search(rf"^{N_TASKS} tasks, ~[\d.]+ h on 2 ranks in all", lines[-1]), lines[-1]
    assert not (tmp_path / "out").exists(), "a dry run must not compute anything"
    assert ok(run_sweep("list", spec, "--count")).stdout.strip() == str(N_TASKS)
    assert len(ok(run_sweep("list", spec)).stdout.strip().splitlines()) == N_TASKS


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
    spec = write_spec(tmp_path, **changes)
    for cmd in (["list"], ["run"], ["merge", "x.h5"]):
        res = run_sweep(cmd[0], spec, *cmd[1:], cwd=tmp_path)
        err = res.stderr.strip().splitlines()
        assert res.returncode == 2, f"{cmd}: exit {res.returncode}\n{res.stderr}"
        assert len(err) == 1 and needle in err[0] and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "x.h5").exists()


# Same matrices, same LU: a task and the one-case run of its settings agree to round-off (measured:
# identical here); 1e-9 of max|K| leaves room for a different BLAS reduction order only.
TASK_VS_CASE_TOL = 1e-9


def test_no_contact_task_equals_the_case_run(tmp_path):
    """A no-contact sweep task: its SIFs are those of one case run of the settings it records."""
    spec = dict(TINY, vary={"crack.b": [1.0], "load.k2a": [1.0], "mesh.n_front": [96], "mesh.band_rings": [2],
                            "solver.sif_rows": [2], "contact.harmonics": [4]},
                friction=[None])
    path = write_spec(tmp_path, spec)
    ok(run_sweep("run", path, "--jobs", "1", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    (task,) = task_files(tmp_path)
    with h5py.File(task, "r") as f:
        got = {lab: {k: f[f"{lab}/sif"][k][()] for k in f[f"{lab}/sif"]} for lab in ("no_contact",)}
        attrs = {lab: dict(f[f"{lab}/sif"].attrs) for lab in ("no_contact",)}
    for lab, keys in (("no_contact", ("KII", "KIII")),):
        case = tmp_path / f"{lab}.yaml"
        text = attrs[lab]["case"]
        case.write_text(text if isinstance(text, str) else text.decode())
        out = tmp_path / f"{lab}.h5"
        ok(run_command([python_executable(), "-m", "bie_mpi", str(case), "--set", f"output.path={out}"],
                        env=sweep_env(), timeout=CMD_TIMEOUT, cwd=tmp_path))
        with h5py.File(out, "r") as f:
            for k in keys:
                want = f["sif"][k][()]
                assert np.abs(got[lab][k] - want).max() <= TASK_VS_CASE_TOL * np.abs(want).max(), (lab, k)


@pytest.mark.parametrize("spec", sorted(p.name for p in (REPO_ROOT / "jobs").glob("*.yaml")))
def test_shipped_specs_list(spec):
    """Every sweep spec in jobs/ resolves: every task's case validates and its mesh builds (--dry-run)."""
    res = ok(run_sweep("list", REPO_ROOT / "jobs" / spec, "--dry-run"))
    count = int(re.search(r"^(\d+) tasks", res.stdout.splitlines()[-1]).group(1))
    assert count > 0 and len([ln for ln in res.stdout.splitlines() if "friction" in ln]) == count
