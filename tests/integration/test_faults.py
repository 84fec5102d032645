"""Reliability (issue 6): bad input, injected faults, SIGTERM mid-run, the memory refusal, warnings.

Every MPI job has a timeout (mpi_util.run_mpi, or the explicit deadline of the SIGTERM test).
`python tests/test_reliability.py` runs the same cases and rewrites the outcome table of
docs/reliability.md from what it observed.
"""
import concurrent.futures
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from mpi_util import REPO_ROOT, has_mpirun, mpi_env, mpirun_executable, python_executable, run_mpi

ERROR_PREFIX = "bie_mpi: error"
# Bad input exits before any numerics (~2 s on 2 ranks here); 60 s leaves room on a loaded machine.
BAD_TIMEOUT = 60
# A small good run (n_front 64) takes ~3 s.
RUN_TIMEOUT = 120
# The SIGTERM test: the long run must stop within this after the signal (the brief: 30 s).
STOP_TIMEOUT = 30
GOOD_CASE = ("material: {E: 200.0e9, nu: 0.25, rho: 7800.0}\ncrack: {a: 1.0, b: 1.0}\n"
             "load: {k2a: 1.0}\nmesh: {n_front: 64}\n")
CONTACT = "contact: {friction: 0.3, normal_pressure: 1.0, harmonics: 4}\n"

mpi = [pytest.mark.mpi, pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")]


def _write(folder, name, text, mode="w"):
    p = folder / name
    if mode == "wb":
        p.write_bytes(text)
    else:
        p.write_text(text)
    return str(p)


def bad_cases(tmp):
    """name -> (argv, fragment the one error line must contain, what was wrong).

    Every argv also gets `--set output.path=<tmp>/out/result.h5` unless it sets its own."""
    ok = _write(tmp, "ok.yaml", GOOD_CASE)
    blocker = tmp / "a_file"
    blocker.write_text("not a folder")
    existing = tmp / "existing.h5"
    existing.write_bytes(b"old result")
    s = lambda *kv: [ok] + [x for item in kv for x in ("--set", item)]  # noqa: E731
    return {
        "case file missing": ([str(tmp / "nope.yaml")], "nope.yaml': not found", "no such file"),
        "malformed YAML": ([_write(tmp, "bad.yaml", "material: {E: 1.0, nu: 0.25\ncrack: [\n")],
                           "malformed YAML at line", "unbalanced brackets"),
        "YAML not a mapping": ([_write(tmp, "list.yaml", "- 1\n- 2\n")], "must be a mapping", "a list"),
        "not UTF-8": ([_write(tmp, "bin.yaml", b"\xff\xfe\x00bad", mode="wb")], "cannot be read", "binary bytes"),
        "missing required key": ([_write(tmp, "noE.yaml", GOOD_CASE.replace("E: 200.0e9, ", ""))],
                                 "material.E: missing", "material.E absent"),
        "misspelled section": (s("materail.E=1"), "did you mean material", "materail"),
        "misspelled key": (s("mesh.nfront=64"), "did you mean n_front", "mesh.nfront"),
        "extra key": (s("load.phase=0.5"), "load.phase: unknown key", "a key the schema lacks"),
        "wrong type": (s("crack.a=big"), "crack.a = 'big': must be float", "a string for a length"),
        "NaN": (s("material.E=.nan"), "material.E = nan: must be finite", "E = .nan"),
        "infinity": (s("load.k2a=.inf"), "load.k2a = inf: must be finite", "k2a = .inf"),
        "huge integer": (s("material.rho=1" + "0" * 400), "material.rho = ", "an int beyond float range"),
        "E <= 0": (s("material.E=-1"), "material.E = -1.0", "E = -1"),
        "nu = 0.5": (s("material.nu=0.5"), "material.nu = 0.5", "incompressible"),
        "rho = 0": (s("material.rho=0"), "material.rho = 0.0", "zero density"),
        "a < b": (s("crack.b=2.0"), "crack.b = 2.0: must be <= crack.a", "b > a"),
        "k2a < 0": (s("load.k2a=-1"), "load.k2a = -1.0", "negative frequency"),
        "k_tau < 0": ([_write(tmp, "kt.yaml", GOOD_CASE + CONTACT.replace("0.3", "-0.1"))],
                      "contact.friction = -0.1", "negative friction coefficient"),
        "q_n = 0": ([_write(tmp, "q0.yaml", GOOD_CASE + CONTACT.replace("1.0, harm", "0, harm"))],
                    "contact.normal_pressure = 0.0", "no pressure with contact"),
        "q_n < 0": ([_write(tmp, "qm.yaml", GOOD_CASE + CONTACT.replace("1.0, harm", "-2.0, harm"))],
                    "contact.normal_pressure = -2.0", "faces pulled apart"),
        "contact without friction": ([_write(tmp, "nof.yaml", GOOD_CASE + "contact: {normal_pressure: 1.0}\n")],
                                     "contact.friction: missing", "kτ not given"),
        "n_front not a multiple of 4": (s("mesh.n_front=30"), "mesh.n_front = 30", "30 elements"),
        "n_front too large": (s("mesh.n_front=8192"), "mesh.n_front = 8192", "beyond MAX_N_FRONT"),
        "band too deep": (s("mesh.band_rings=8"), "mesh.band_rings = 8", "band beyond the curvature limit"),
        "sif_rows > band_rings": (s("solver.sif_rows=6"), "solver.sif_rows = 6", "fit rows outside the band"),
        "coarse mesh not coarser": (s("mesh.richardson_n_front=64"), "mesh.richardson_n_front = 64: must be <",
                                    "richardson_n_front = n_front"),
        "two meshes with contact": ([_write(tmp, "rc.yaml", GOOD_CASE + CONTACT)] + [
            "--set", "mesh.richardson_n_front=48"], "mesh.richardson_n_front = 48: only for contact: null (friction runs",
            "richardson_n_front with friction"),
        "bad PETSc option string": (s("petsc_options='-ksp_type \"gmres'"), "petsc_options", "unbalanced quote"),
        "output not .h5": (s(f"output.path={tmp}/out/result.txt"), "output.path", "result.txt"),
        "output folder is a file": (s(f"output.path={blocker}/out.h5"), "cannot create folder", "parent is a file"),
        "output unwritable": (s("output.path=/proc/bie_mpi_out.h5"), "cannot write in folder", "/proc"),
        "output exists": (s(f"output.path={existing}"), "pass --overwrite", "an earlier result, no --overwrite"),
        "--set without =": (s("mesh.n_front"), "must be section.key=value", "--set mesh.n_front"),
    }


def _error_lines(stderr):
    return [ln for ln in stderr.splitlines() if ln.startswith(ERROR_PREFIX)]


def _run_bad(tmp, name, argv):
    out = tmp / "out" / "result.h5"
    if not any(a.startswith("output.path=") for a in argv):
        argv = [*argv, "--set", f"output.path={out}"]
    t0 = time.perf_counter()
    res = run_mpi(2, argv, timeout=BAD_TIMEOUT, cwd=tmp)
    return res, time.perf_counter() - t0


def _check_bad(tmp, name, fragment, res):
    lines = _error_lines(res.stderr)
    assert res.returncode == 2, f"{name}: exit {res.returncode}\n{res.stderr}"
    assert len(lines) == 1, f"{name}: {res.stderr}"
    assert fragment in lines[0], f"{name}: {lines[0]!r} lacks {fragment!r}"
    assert "Traceback" not in res.stderr, name
    assert not (tmp / "out" / "result.h5").exists(), name
    assert not list(tmp.rglob("*.tmp-*")), name
    return lines[0]


@pytest.mark.parametrize("_", [0], ids=["all"])
@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_bad_cases_under_mpirun(tmp_path, _):
    """33 bad inputs under mpirun -n 2, four at a time: status 2, one error line naming the key, no file."""
    cases = {}
    for name in bad_cases(tmp_path):  # each in its own folder so no case sees another's output
        folder = tmp_path / f"c{len(cases):02d}"
        folder.mkdir()
        cases[name] = (folder, *bad_cases(folder)[name])
    assert len(cases) >= 20
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        futures = {name: pool.submit(_run_bad, folder, name, argv) for name, (folder, argv, _f, _w) in cases.items()}
        results = {name: f.result() for name, f in futures.items()}
    existing = cases["output exists"][0] / "existing.h5"
    assert existing.read_bytes() == b"old result"
    failures = []
    for name, (folder, argv, fragment, _w) in cases.items():
        try:
            _check_bad(folder, name, fragment, results[name][0])
        except AssertionError as exc:
            failures.append(str(exc))
    assert not failures, "\n".join(failures)


# --- faults ----------------------------------------------------------------------------------------

def _small(tmp, extra=(), env=None, timeout=RUN_TIMEOUT):
    case = _write(tmp, "ok.yaml", GOOD_CASE)
    out = tmp / "result.h5"
    res = run_mpi(2, [case, "--set", f"output.path={out}", *extra], timeout=timeout, cwd=tmp, extra_env=env)
    return res, out


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_exception_on_rank1_aborts_all(tmp_path):
    """BIE_MPI_FAULT_RANK=1 (test hook): rank 1 raises after PETSc init while rank 0 is in the run."""
    t0 = time.perf_counter()
    res, out = _small(tmp_path, env={"BIE_MPI_FAULT_RANK": "1"}, timeout=BAD_TIMEOUT)
    assert time.perf_counter() - t0 < BAD_TIMEOUT
    assert res.returncode != 0
    lines = _error_lines(res.stderr)
    fault = [ln for ln in lines if "error on rank 1: InjectedFault" in ln]
    assert len(fault) == 1, res.stderr
    # The only other line allowed: rank 0 reporting the SIGTERM with which MPI_Abort took it down.
    assert all("stopped by SIGTERM" in ln for ln in lines if ln not in fault), res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists() and not list(tmp_path.rglob("*.tmp-*"))


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_petsc_error_is_one_line(tmp_path):
    """A PETSc error (here: LU asked of MPIDense itself, which PETSc 3.18 lacks) is one line per rank."""
    res, out = _small(tmp_path, extra=["-bie_mat_type", "dense"], timeout=BAD_TIMEOUT)
    assert res.returncode != 0
    lines = _error_lines(res.stderr)
    assert lines and all("Error: error code" in ln and "does not support matrix type mpidense" in ln
                         for ln in lines if "error on rank" in ln), res.stderr
    assert not [ln for ln in res.stderr.splitlines() if ln.startswith("[0] ") or ln.startswith("[1] ")], res.stderr
    assert not out.exists()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_exception_in_input_check(tmp_path):
    """An unexpected exception inside rank 0's input check: one line, every rank exits, status 1."""
    res, out = _small(tmp_path, env={"BIE_MPI_FAULT_RANK": "0", "BIE_MPI_FAULT_STAGE": "check"},
                      timeout=BAD_TIMEOUT)
    assert res.returncode == 1, res.stderr
    lines = _error_lines(res.stderr)
    assert len(lines) == 1 and "internal error while checking the input: InjectedFault" in lines[0], res.stderr
    assert not out.exists()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_warnings_coarse_mesh_and_unused_petsc_option(tmp_path):
    """k2a = 40 on n_front 64 (1.4 elements per wavelength) warns and runs; -ksp_typo is reported unused."""
    res, out = _small(tmp_path, extra=["--set", "load.k2a=40", "-ksp_typo", "gmres", "-bie_mat_type", "scalapack"])
    assert res.returncode == 0, res.stderr
    warn = [ln for ln in res.stderr.splitlines() if ln.startswith("bie_mpi: WARNING")]
    assert len(warn) == 2, res.stderr
    assert "mesh too coarse for load.k2a = 40: 1.43 elements per shear wavelength" in warn[0]
    assert "PETSc options not used" in warn[1] and "-ksp_typo gmres" in warn[1]
    assert "bie_mat_type" not in warn[1]  # queried by assembly.py: used
    assert "bie_mpi: memory: about" in res.stdout
    assert out.is_file()


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_memory_refusal(tmp_path):
    """n_front 1024 (22 259 quarter elements, ~80 GB per rank) is refused before assembling, quickly."""
    from bie_mpi.app import memory
    avail = memory.available_bytes()
    if avail is None or avail > 150e9:
        pytest.skip("MemAvailable unknown or above the case's ~160 GB")
    t0 = time.perf_counter()
    res, out = _small(tmp_path, extra=["--set", "mesh.n_front=1024"], timeout=BAD_TIMEOUT)
    took = time.perf_counter() - t0
    lines = _error_lines(res.stderr)
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert "memory: the case needs about" in lines[0] and "--allow-memory" in lines[0] and "GB is available" in lines[0]
    assert "assembled" not in res.stdout
    assert took < 30, took
    assert not out.exists()


def _children(pid):
    """Pids of the direct children of `pid` (the ranks mpirun started), from /proc."""
    out = []
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as fh:
                out += [int(p) for p in fh.read().split()]
    except OSError:
        pass
    return out


def _sigterm_run(tmp_path, delay=1.0):
    """Start the n_front 384 run, wait for "elements" on stdout, SIGTERM mpirun's process group after
    `delay` s; return (exit status, seconds to stop, stdout after the signal, stderr, rank pids)."""
    out = tmp_path / "result.h5"
    cmd = [mpirun_executable(), "-n", "2", "--oversubscribe", python_executable(), "-m", "bie_mpi",
           str(REPO_ROOT / "cases" / "penny.yaml"), "--set", "mesh.n_front=384", "--set", f"output.path={out}"]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=mpi_env(), cwd=tmp_path, start_new_session=True)
    ranks = []
    try:
        deadline = time.monotonic() + 120
        seen = []
        for line in proc.stdout:  # wait for the run to be under way
            seen.append(line)
            if "elements" in line:
                break
            assert time.monotonic() < deadline, "".join(seen)
        ranks = _children(proc.pid)
        time.sleep(delay)  # inside the assembly
        os.killpg(proc.pid, signal.SIGTERM)
        t0 = time.monotonic()
        rest, err = proc.communicate(timeout=STOP_TIMEOUT)
        stopped = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for pid in ranks:  # ranks live in their own process groups: end them by id if still there
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    return proc.returncode, stopped, rest, err, ranks


# Seconds a rank may take to exit after mpirun returned: faults.py's 3 s wait plus MPI teardown.
RANK_EXIT_GRACE = 15.0


def _proc_state(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2]
    except OSError:
        return None


@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_sigterm_mid_run_then_rerun(tmp_path):
    """SIGTERM to mpirun's process group during assembly of a ~20–60 s run: it stops within 30 s,
    nothing under the final name, no temporary file; a re-run (small mesh) completes."""
    out = tmp_path / "result.h5"
    status, stopped, rest, err, ranks = _sigterm_run(tmp_path)
    assert status != 0
    assert stopped < STOP_TIMEOUT
    assert "wrote" not in rest
    lines = _error_lines(err)
    assert lines and all("stopped by SIGTERM" in ln for ln in lines), err
    assert "Traceback" not in err
    assert not out.exists()
    assert not list(tmp_path.rglob("*.tmp-*"))
    # every rank is gone: a rank other than 0 waits up to 3 s for rank 0 before it exits (faults.py),
    # so allow RANK_EXIT_GRACE seconds after mpirun has returned
    deadline = time.monotonic() + RANK_EXIT_GRACE
    alive = lambda pid: os.path.exists(f"/proc/{pid}") and _proc_state(pid) not in ("Z", None)
    while any(alive(pid) for pid in ranks) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in ranks if alive(pid)]
    res = run_mpi(2, [str(REPO_ROOT / "cases" / "penny.yaml"), "--set", "mesh.n_front=64",
                      "--set", f"output.path={out}"], timeout=RUN_TIMEOUT, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert out.is_file() and not list(tmp_path.rglob("*.tmp-*"))


# --- serial units: memory estimate, condition estimates, output clean-up ----------------------------

def _case(**mesh):
    from bie_mpi import config as casemod
    raw = {"material": {"E": 200e9, "nu": 0.25, "rho": 7800.0}, "crack": {"a": 1.0, "b": 1.0},
           "load": {"k2a": 1.0}, "mesh": mesh}
    return casemod.validate(raw)


def test_memory_estimate_matches_measured_peaks():
    """Measured peak RSS per rank (complex, 2 ranks, no contact, `/usr/bin/time` of the CLI run):
    0.36 GB (n_front 256), 1.26 GB (384); the estimate must cover them, overstating by at most 25 %."""
    from bie_mpi.app import memory
    from bie_mpi.bem import mesh as meshmod
    for n_front, measured in ((256, 0.36e9), (384, 1.26e9)):
        case = _case(n_front=n_front)
        est = memory.estimate(case, meshmod.build(case), ranks=2)["per_rank"]
        assert measured <= est <= 1.25 * measured, (n_front, est)


def test_memory_estimate_covers_a_contact_run():
    """cases/penny_friction.yaml (n_front 128, 16 harmonics, complex), measured peak RSS per rank:
    0.334 GB on 1 rank, 0.288 GB on 2 (LU in place); covered, overstated by at most 30 %."""
    import yaml
    from bie_mpi import config as casemod
    from bie_mpi.app import memory
    from bie_mpi.bem import mesh as meshmod
    case = casemod.validate(yaml.safe_load((REPO_ROOT / "cases" / "penny_friction.yaml").read_text()))
    for ranks, measured in ((1, 0.334e9), (2, 0.288e9)):
        est = memory.estimate(case, meshmod.build(case), ranks=ranks)["per_rank"]
        assert measured <= est <= 1.3 * measured, (ranks, est)


def test_memory_contact_harmonics_and_refusal_text():
    from bie_mpi.app import memory
    from bie_mpi.bem import mesh as meshmod
    case = _case(n_front=64)
    case["contact"] = {"friction": 0.3, "normal_pressure": 1.0, "harmonics": 16, "tol": 1e-8, "max_iter": 10,
                       "step": 1.0, "min_ppw": 10.0, "anderson": 5, "report_every": 1}
    mesh = meshmod.build(case)
    h = np.sqrt(mesh.areas.max())
    expect = sum(1 for k in range(1, 32, 2) if 2 * np.pi / (k * h) >= 10.0)
    assert memory.resolved_harmonics(case, mesh) == expect
    one = memory.estimate(case, mesh, ranks=1)
    two = memory.estimate(case, mesh, ranks=2)
    assert two["groups"] == min(2, expect) and two["per_rank"] < one["per_rank"]
    info, refusal, _ = memory.check(case, mesh, 2, 2, allow=False, available=1e6)
    assert refusal and "\n" not in refusal and "--allow-memory" in refusal
    assert memory.check(case, mesh, 2, 2, allow=True, available=1e6)[1] is None
    assert memory.check(case, mesh, 2, 2, allow=False, available=1e15)[1] is None


def test_cond1_dense():
    from bie_mpi.solve import conditioning
    rng = np.random.default_rng(1)
    a = rng.normal(size=(40, 40)) + 1j * rng.normal(size=(40, 40))
    exact = np.linalg.cond(a, 1)
    est = conditioning.cond1_dense(a)
    assert exact / 3 <= est <= exact * 1.0000001
    singular = a.copy()
    singular[:, 3] = singular[:, 5]
    assert conditioning.cond1_dense(singular) > 1e13 or not np.isfinite(conditioning.cond1_dense(singular))
    assert conditioning.cond1_dense(np.zeros((3, 3))) == np.inf
    assert conditioning.conditioning_message(3, 1e3) is None
    msg = conditioning.conditioning_message(5, 1e12)
    assert "harmonic k = 5" in msg and "1e+12" in msg and "\n" not in msg
    assert "singular" in conditioning.conditioning_message(1, np.inf)


def test_cond1_rows_serial():
    """The distributed estimator on one rank: a lower bound of cond1, within a factor of a few."""
    from mpi4py import MPI
    from bie_mpi.solve import conditioning
    rng = np.random.default_rng(2)
    h = rng.normal(size=(30, 30)) + 1j * rng.normal(size=(30, 30))
    shift = 0.5 + 2j
    s = h + shift * np.eye(30)
    solve = lambda b: np.linalg.solve(s, b)  # noqa: E731
    est = conditioning.cond1_rows(h, np.arange(30), shift, solve, MPI.COMM_SELF)
    exact = np.linalg.cond(s, 1)
    assert exact / 10 <= est <= exact * (1 + 1e-12)
    # rows held out of order (ScaLAPACK's block-cyclic rows): the same estimate
    perm = rng.permutation(30)
    assert conditioning.cond1_rows(h[perm], perm, shift, solve, MPI.COMM_SELF) == pytest.approx(est, rel=1e-12)


def test_output_write_leaves_nothing_on_interrupt(tmp_path, monkeypatch):
    """signals.Interrupted raised while writing: no file under the final name, no temporary."""
    from bie_mpi.runtime import signals
    from bie_mpi.results import writer as output
    import h5py
    path = tmp_path / "r.h5"

    def boom(*a, **k):
        raise signals.Interrupted(signal.SIGTERM)
    monkeypatch.setattr(h5py.Group, "create_dataset", boom)
    with pytest.raises(signals.Interrupted):
        output.write(str(path), {"x": 1}, {"g": ({"d": [1, 2]}, {})})
    assert not path.exists() and not list(tmp_path.iterdir())


def test_stale_temporary_listed_only_for_dead_pids(tmp_path):
    from bie_mpi.results import writer as output
    path = tmp_path / "r.h5"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f"r.h5.tmp-{dead.pid}").write_text("x")
    (tmp_path / f"r.h5.tmp-{os.getpid()}").write_text("x")   # alive: must be kept
    stale = output.stale_temporaries(str(path))
    assert stale == [str(tmp_path / f"r.h5.tmp-{dead.pid}")]


def test_check_writable_probe(tmp_path):
    from bie_mpi.results import writer as output
    assert output.check_writable(str(tmp_path / "x.h5"), False) is None
    assert not list(tmp_path.iterdir())  # the probe is gone
    assert "is a folder" in output.check_writable(str(tmp_path), True)
    assert "not a usable file name" in output.check_writable("a\x00b.h5", False)


# --- the docs table -----------------------------------------------------------------------------------

def _doc_rows(tmp):
    """Run the bad cases and faults; return markdown table rows of what happened."""
    rows = []
    for name in bad_cases(tmp):
        folder = tmp / f"d{len(rows):02d}"
        folder.mkdir()
        argv, fragment, what = bad_cases(folder)[name]
        res, took = _run_bad(folder, name, argv)
        line = (_error_lines(res.stderr) or ["(no error line)"])[0]
        rows.append(f"| {name} | {what} | {res.returncode} | `{line}` | {took:.1f} s |")
    return rows


def _fault_rows(tmp):
    rows = []

    def row(name, what, folder, res_or_none, took, status=None, lines=None, extra=""):
        res = res_or_none
        status = res.returncode if status is None else status
        lines = [ln for ln in (res.stderr if res else lines).splitlines()
                 if ln.startswith("bie_mpi: error") or ln.startswith("bie_mpi: WARNING")]
        left = "none" if not list(folder.rglob("*.tmp-*")) else "TEMPORARY LEFT"
        final = "written" if (folder / "result.h5").exists() else "none"
        shown = "<br>".join(f"`{ln}`" for ln in lines) or "(none)"
        rows.append(f"| {name} | {what} | {status} | {shown} | {final} / {left} | {took:.1f} s{extra} |")

    for name, what, extra, env in (
        ("exception on rank 1", "BIE_MPI_FAULT_RANK=1 (raises after PETSc init)", [], {"BIE_MPI_FAULT_RANK": "1"}),
        ("exception in the input check", "BIE_MPI_FAULT_RANK=0 BIE_MPI_FAULT_STAGE=check", [],
         {"BIE_MPI_FAULT_RANK": "0", "BIE_MPI_FAULT_STAGE": "check"}),
        ("PETSc error", "-bie_mat_type dense on 2 ranks (no LU for MPIDense)", ["-bie_mat_type", "dense"], None),
        ("coarse mesh, unknown option", "load.k2a=40 on n_front 64; -ksp_typo gmres",
         ["--set", "load.k2a=40", "-ksp_typo", "gmres"], None),
        ("memory", "mesh.n_front=1024 (~80 GB per rank)", ["--set", "mesh.n_front=1024"], None),
    ):
        folder = tmp / f"f{len(rows):02d}"
        folder.mkdir()
        t0 = time.perf_counter()
        res, out = _small(folder, extra=extra, env=env, timeout=BAD_TIMEOUT)
        row(name, what, folder, res, time.perf_counter() - t0)
    folder = tmp / "sigterm"
    folder.mkdir()
    status, stopped, rest, err, ranks = _sigterm_run(folder)
    row("SIGTERM mid-run", "kill -TERM to mpirun's group 1 s into the assembly of n_front 384", folder, None,
        stopped, status=status, lines=err, extra=" to stop")
    t0 = time.perf_counter()
    res = run_mpi(2, [str(REPO_ROOT / "cases" / "penny.yaml"), "--set", "mesh.n_front=64",
                      "--set", f"output.path={folder / 'result.h5'}"], timeout=RUN_TIMEOUT, cwd=folder)
    row("re-run after SIGTERM", "same output path, n_front 64", folder, res, time.perf_counter() - t0)
    return rows


def _replace(text, tag, table):
    start, end = f"<!-- {tag}:start -->", f"<!-- {tag}:end -->"
    head, rest = text.split(start, 1)
    return head + start + "\n" + table + "\n" + end + rest.split(end, 1)[1]


def write_docs():
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        bad = _doc_rows(Path(d) / "bad") if (Path(d) / "bad").mkdir() is None else None
        fault = _fault_rows(Path(d) / "faults") if (Path(d) / "faults").mkdir() is None else None
    doc = REPO_ROOT / "docs" / "reliability.md"
    text = doc.read_text()
    text = _replace(text, "bad-inputs", "\n".join(
        ["| case | what was wrong | exit | the one stderr line | wall |", "|---|---|---|---|---|", *bad]))
    text = _replace(text, "faults", "\n".join(
        ["| fault | how injected | exit (mpirun) | bie_mpi lines on stderr | final file / temporaries | wall |",
         "|---|---|---|---|---|---|", *fault]))
    doc.write_text(text)


if __name__ == "__main__":
    write_docs()
