"""Sweeps check what they merge (issue 17, "No silent wrong results"): a sweep folder re-run after its spec
changed recomputes exactly what changed and merges to what a fresh sweep of the new spec gives; a merge
without the re-run, or over a truncated task file, is refused naming the task, its file and the key;
the merged file goes only where it cannot be mistaken for a task or silently replace another.

One small sweep (2 tasks: k2a = 0, 1 on n_front 64, no contact and kτ = 0.3) is computed once;
each scenario copies its folder and changes the spec."""
import os
import re
import shutil

import h5py
import numpy as np
import pytest
import yaml

from mpi_util import REPO_ROOT
from silent_runs import merged_curves
from sweep_runs import SWEEP_TIMEOUT, needs_complex, ok, run_sweep, task_files, write_spec

pytestmark = needs_complex

# Penny only, so n_front 64 keeps the 2-ring band within the crack (a/b = 2 would need >= 88); what is
# checked (staleness, reuse by value, merges equal to fresh sweeps) does not depend on the mesh size.
VARY = {"crack.b": [1.0], "load.k2a": [0.0, 1.0], "mesh.n_front": [64], "mesh.band_rings": [2],
        "solver.sif_rows": [2], "contact.harmonics": [4]}
SMALL = {"base": str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"), "vary": VARY, "friction": [None, 0.3],
         "contact": {"normal_pressure": 1.0}, "output": "out"}
RUN = ("--jobs", "2", "--ranks", "1")
# The same tasks on the same rank count are the same floating-point operations (measured: identical).
MERGE_TOL = 1e-12


def spec_with(**vary):
    return dict(SMALL, vary={**VARY, **vary})


def sweep(folder, spec):
    """Run `spec` in `folder` (tasks not done only) and return the `run` result."""
    return ok(run_sweep("run", write_spec(folder, spec), *RUN, timeout=SWEEP_TIMEOUT))


def merge(folder, name="merged.h5"):
    ok(run_sweep("merge", folder / "spec.yaml", folder / name))
    return folder / name


def to_run(res):
    """(tasks, to run) from `sweep run`'s first line."""
    m = re.search(r"(\d+) tasks, (\d+) to run", res.stdout)
    assert m, res.stdout
    return int(m.group(1)), int(m.group(2))


def stats(folder):
    return {p.name: (os.stat(p).st_ino, os.stat(p).st_mtime_ns, os.stat(p).st_size) for p in task_files(folder)}


def assert_same_curves(a, b):
    ca, cb = merged_curves(a), merged_curves(b)
    assert sorted(ca) == sorted(cb) and ca
    for name in ca:
        np.testing.assert_allclose(ca[name], cb[name], rtol=0, atol=MERGE_TOL, err_msg=name)


def one_line(res, status=2):
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == status and len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    return lines[0]


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    """The small sweep, run and merged once: its folder."""
    folder = tmp_path_factory.mktemp("first")
    sweep(folder, SMALL)
    merge(folder)
    return folder


def copy_of(first, folder, spec):
    """`first`'s task files (not its logs or merge) in `folder`, with `spec` written there."""
    folder.mkdir(exist_ok=True)
    (folder / "out").mkdir()
    for p in task_files(first):
        shutil.copy2(p, folder / "out" / p.name)
    write_spec(folder, spec)
    return folder


def test_changed_mesh_recomputes_every_task_and_merges_as_a_fresh_sweep(first, tmp_path):
    """(a) mesh.n_front 64 → 80 (a key with one value: the names stay): both tasks are stale, `list` says
    so naming the key, `run` recomputes both, and the merge equals a fresh sweep of n_front 80."""
    spec = spec_with(**{"mesh.n_front": [80]})
    here = copy_of(first, tmp_path / "here", spec)
    listed = ok(run_sweep("list", here / "spec.yaml")).stdout
    assert listed.count("[stale: ") == 2 and listed.count("mesh.n_front: recorded 64, the spec asks 80") == 2, listed
    assert to_run(sweep(here, spec)) == (2, 2)
    logs = "".join(p.read_text() for p in (here / "out").glob("*.log"))
    assert logs.count("recomputed (stale: ") == 2 and "mesh.n_front: recorded 64, the spec asks 80" in logs, logs
    fresh = tmp_path / "fresh"
    assert to_run(sweep(fresh, spec)) == (2, 2)
    assert_same_curves(merge(here), merge(fresh))
    with h5py.File(here / "merged.h5", "r") as f:
        assert yaml.safe_load(f.attrs["base_case"])["mesh"]["n_front"] == 80
    assert to_run(sweep(here, spec)) == (2, 0)              # now done: nothing to run


def test_inserted_k2a_runs_only_the_new_task(first, tmp_path):
    """(b) k2a = 0.5 inserted between 0 and 1: the task ids shift but the files are named by value, so
    only the new task runs, the others' files are untouched, and the merge (every k2a once) equals a
    fresh sweep of the three values."""
    spec = spec_with(**{"load.k2a": [0.0, 0.5, 1.0]})
    here = copy_of(first, tmp_path / "here", spec)
    before = stats(here)
    assert to_run(sweep(here, spec)) == (3, 1)
    after = stats(here)
    assert set(after) == set(before) | {"task_load.k2a=0.5.h5"}
    assert {k: after[k] for k in before} == before
    fresh = tmp_path / "fresh"
    assert to_run(sweep(fresh, spec)) == (3, 3)
    assert_same_curves(merge(here), merge(fresh))
    curves = merged_curves(here / "merged.h5")
    for name in ("a_over_b=1/no_contact", "a_over_b=1/k_tau=0.3"):
        assert list(curves[f"{name}/k2a"]) == [0.0, 0.5, 1.0] and list(curves[f"{name}/task"]) == [0, 1, 2]


@pytest.mark.parametrize("change, key", [
    ({"vary": {**VARY, "solver.near_factor": [2.5]}}, "no_contact: solver.near_factor: recorded 3.0, the spec asks 2.5"),
    ({"contact": {"normal_pressure": 2.0}}, "k_tau=0.3: contact.normal_pressure: recorded 1.0, the spec asks 2.0"),
    ({"contact": {"normal_pressure": 1.0, "tol": 1e-6}}, "k_tau=0.3: contact.tol: recorded 1e-08, the spec asks 1e-06"),
    ({"base": "edited.yaml"}, "no_contact: material.nu: recorded 0.25, the spec asks 0.3"),
], ids=["vary", "contact pressure", "contact tol", "base case file"])
def test_merge_without_rerun_is_refused_naming_the_key(first, tmp_path, change, key):
    """(c) a spec (or its base case file) changed after the tasks ran: `list` marks the tasks stale and
    `merge` refuses, naming the first task, its file and the first differing key; nothing is written."""
    (tmp_path / "edited.yaml").write_text((REPO_ROOT / "tests" / "cases" / "penny_constant.yaml").read_text().replace("nu: 0.25", "nu: 0.3"))
    here = copy_of(first, tmp_path, dict(SMALL, **change))
    listed = ok(run_sweep("list", here / "spec.yaml")).stdout
    assert listed.count("[stale: ") == 2 and key in listed, listed
    res = run_sweep("merge", here / "spec.yaml", here / "merged.h5")
    line = one_line(res)
    task0 = here / "out" / "task_load.k2a=0.0.h5"
    assert line == f"bie_mpi.sweep: error: merge: task 0 is stale (and 1 more): {task0}: {key}; `sweep run` recomputes it"
    assert not (here / "merged.h5").exists()


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_damaged_task_file_is_unreadable_named_and_recomputed(first, tmp_path, damage):
    """A task file cut short (a copy interrupted, a full disk elsewhere) or overwritten with garbage:
    `list` marks it unreadable, `merge` names it, `run` recomputes it alone; the merge then equals the
    first sweep's."""
    here = copy_of(first, tmp_path, SMALL)
    bad = here / "out" / "task_load.k2a=1.0.h5"
    if damage == "truncated":
        os.truncate(bad, bad.stat().st_size // 2)
    else:
        with open(bad, "r+b") as fh:
            fh.write(b"garbage " * 64)
    listed = ok(run_sweep("list", here / "spec.yaml")).stdout
    assert f"[unreadable: {bad}: cannot be read (OSError)]" in listed, listed
    line = one_line(run_sweep("merge", here / "spec.yaml", here / "merged.h5"))
    assert line == (f"bie_mpi.sweep: error: merge: task 1 is unreadable: {bad}: cannot be read (OSError); "
                    f"`sweep run` recomputes it")
    if damage == "garbage":
        return                                              # recomputing is the same for both: once is enough
    good = stats(here)["task_load.k2a=0.0.h5"]
    assert to_run(sweep(here, SMALL)) == (2, 1)
    assert stats(here)["task_load.k2a=0.0.h5"] == good
    assert_same_curves(merge(here), first / "merged.h5")


def test_merge_output_inside_the_task_folder_or_existing_is_refused(first, tmp_path):
    inside = first / "out" / "merged.h5"
    line = one_line(run_sweep("merge", first / "spec.yaml", inside))
    assert line == (f"bie_mpi.sweep: error: merge: {inside}: inside the task folder {first / 'out'}; "
                    f"write the merged file elsewhere")
    assert not inside.exists()
    existing = tmp_path / "old.h5"
    existing.write_bytes(b"an earlier merge")
    line = one_line(run_sweep("merge", first / "spec.yaml", existing))
    assert line == f"bie_mpi.sweep: error: merge: {existing}: exists; pass --overwrite to replace it"
    assert existing.read_bytes() == b"an earlier merge"
    ok(run_sweep("merge", first / "spec.yaml", existing, "--overwrite"))
    assert_same_curves(existing, first / "merged.h5")
