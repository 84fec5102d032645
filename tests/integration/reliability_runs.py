"""What the reliability tests share (tests/integration/test_bad_cases.py, test_faults.py): the bad inputs,
a small good run, the SIGTERM run, and the generator of docs/reliability.md's outcome tables.

Every MPI job has a timeout (mpi_util.run_mpi, or the explicit deadline of the SIGTERM run).
`python tests/integration/reliability_runs.py` runs the same cases as the tests and rewrites the
outcome tables of docs/reliability.md from what it observed.
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

if __name__ == "__main__":  # run as a script: mpi_util is one folder up
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mpi_util import REPO_ROOT, mpi_env, mpirun_executable, python_executable, run_mpi  # noqa: E402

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


def write_file(folder, name, text, mode="w"):
    """folder/name holding text (bytes with mode "wb"); its path as a string."""
    p = folder / name
    if mode == "wb":
        p.write_bytes(text)
    else:
        p.write_text(text)
    return str(p)


def bad_cases(tmp):
    """name -> (argv, fragment the one error line must contain, what was wrong).

    Every argv also gets `--set output.path=<tmp>/out/result.h5` unless it sets its own."""
    ok = write_file(tmp, "ok.yaml", GOOD_CASE)
    blocker = tmp / "a_file"
    blocker.write_text("not a folder")
    existing = tmp / "existing.h5"
    existing.write_bytes(b"old result")
    s = lambda *kv: [ok] + [x for item in kv for x in ("--set", item)]  # noqa: E731
    return {
        "case file missing": ([str(tmp / "nope.yaml")], "nope.yaml': not found", "no such file"),
        "malformed YAML": ([write_file(tmp, "bad.yaml", "material: {E: 1.0, nu: 0.25\ncrack: [\n")],
                           "malformed YAML at line", "unbalanced brackets"),
        "YAML not a mapping": ([write_file(tmp, "list.yaml", "- 1\n- 2\n")], "must be a mapping", "a list"),
        "not UTF-8": ([write_file(tmp, "bin.yaml", b"\xff\xfe\x00bad", mode="wb")], "cannot be read", "binary bytes"),
        "missing required key": ([write_file(tmp, "noE.yaml", GOOD_CASE.replace("E: 200.0e9, ", ""))],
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
        "k_tau < 0": ([write_file(tmp, "kt.yaml", GOOD_CASE + CONTACT.replace("0.3", "-0.1"))],
                      "contact.friction = -0.1", "negative friction coefficient"),
        "q_n = 0": ([write_file(tmp, "q0.yaml", GOOD_CASE + CONTACT.replace("1.0, harm", "0, harm"))],
                    "contact.normal_pressure = 0.0", "no pressure with contact"),
        "q_n < 0": ([write_file(tmp, "qm.yaml", GOOD_CASE + CONTACT.replace("1.0, harm", "-2.0, harm"))],
                    "contact.normal_pressure = -2.0", "faces pulled apart"),
        "contact without friction": ([write_file(tmp, "nof.yaml", GOOD_CASE + "contact: {normal_pressure: 1.0}\n")],
                                     "contact.friction: missing", "kτ not given"),
        "n_front not a multiple of 4": (s("mesh.n_front=30"), "mesh.n_front = 30", "30 elements"),
        "n_front too large": (s("mesh.n_front=8192"), "mesh.n_front = 8192", "beyond MAX_N_FRONT"),
        "band too deep": (s("mesh.band_rings=8"), "mesh.band_rings = 8", "band beyond the curvature limit"),
        "sif_rows > band_rings": (s("solver.sif_rows=6"), "solver.sif_rows = 6", "fit rows outside the band"),
        "retired key": (s("mesh.richardson_n_front=64"), "mesh.richardson_n_front: retired with the two-mesh",
                        "the first version's two-mesh key"),
        "bad PETSc option string": (s("petsc_options='-ksp_type \"gmres'"), "petsc_options", "unbalanced quote"),
        "output not .h5": (s(f"output.path={tmp}/out/result.txt"), "output.path", "result.txt"),
        "output folder is a file": (s(f"output.path={blocker}/out.h5"), "cannot create folder", "parent is a file"),
        "output unwritable": (s("output.path=/proc/bie_mpi_out.h5"), "cannot write in folder", "/proc"),
        "output exists": (s(f"output.path={existing}"), "pass --overwrite", "an earlier result, no --overwrite"),
        "--set without =": (s("mesh.n_front"), "must be section.key=value", "--set mesh.n_front"),
    }


def error_lines(stderr):
    """The "bie_mpi: error" lines of a run's stderr."""
    return [ln for ln in stderr.splitlines() if ln.startswith(ERROR_PREFIX)]


def run_bad(tmp, name, argv):
    """One bad input on 2 ranks (output tmp/out/result.h5 unless argv sets one): (result, seconds)."""
    out = tmp / "out" / "result.h5"
    if not any(a.startswith("output.path=") for a in argv):
        argv = [*argv, "--set", f"output.path={out}"]
    t0 = time.perf_counter()
    res = run_mpi(2, argv, timeout=BAD_TIMEOUT, cwd=tmp)
    return res, time.perf_counter() - t0


def check_bad(tmp, name, fragment, res):
    """Exit 2, one error line containing fragment, no traceback, no output, no temporary: the line."""
    lines = error_lines(res.stderr)
    assert res.returncode == 2, f"{name}: exit {res.returncode}\n{res.stderr}"
    assert len(lines) == 1, f"{name}: {res.stderr}"
    assert fragment in lines[0], f"{name}: {lines[0]!r} lacks {fragment!r}"
    assert "Traceback" not in res.stderr, name
    assert not (tmp / "out" / "result.h5").exists(), name
    assert not list(tmp.rglob("*.tmp-*")), name
    return lines[0]


# --- a small good run, the SIGTERM run -------------------------------------------------------------

def run_small(tmp, extra=(), env=None, timeout=RUN_TIMEOUT):
    """The good case (n_front 64) on 2 ranks in tmp, output tmp/result.h5: (result, output path)."""
    case = write_file(tmp, "ok.yaml", GOOD_CASE)
    out = tmp / "result.h5"
    res = run_mpi(2, [case, "--set", f"output.path={out}", *extra], timeout=timeout, cwd=tmp, extra_env=env)
    return res, out


def children(pid):
    """Pids of the direct children of `pid` (the ranks mpirun started), from /proc."""
    out = []
    try:
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/children") as fh:
                out += [int(p) for p in fh.read().split()]
    except OSError:
        pass
    return out


def sigterm_run(tmp_path, delay=1.0):
    """Start the n_front 384 run, wait for "elements" on stdout, SIGTERM mpirun's process group after
    `delay` s; return (exit status, seconds to stop, stdout after the signal, stderr, rank pids)."""
    out = tmp_path / "result.h5"
    cmd = [mpirun_executable(), "-n", "2", "--oversubscribe", python_executable(), "-m", "bie_mpi",
           str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"), "--set", "mesh.n_front=384", "--set", f"output.path={out}"]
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
        ranks = children(proc.pid)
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


# Seconds a rank may take to exit after mpirun returned: app/cli.py's SIGNAL_GRACE wait plus MPI teardown.
RANK_EXIT_GRACE = 15.0


def proc_state(pid):
    """The state letter of /proc/PID/stat (Z: zombie), None when the process is gone."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2]
    except OSError:
        return None


# --- the docs table -----------------------------------------------------------------------------------

def _doc_rows(tmp):
    """Run the bad cases and faults; return markdown table rows of what happened."""
    rows = []
    for name in bad_cases(tmp):
        folder = tmp / f"d{len(rows):02d}"
        folder.mkdir()
        argv, fragment, what = bad_cases(folder)[name]
        res, took = run_bad(folder, name, argv)
        line = (error_lines(res.stderr) or ["(no error line)"])[0]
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
        ("memory", "mesh.n_front=1024 (~60 GB per rank)", ["--set", "mesh.n_front=1024"], None),
    ):
        folder = tmp / f"f{len(rows):02d}"
        folder.mkdir()
        t0 = time.perf_counter()
        res, out = run_small(folder, extra=extra, env=env, timeout=BAD_TIMEOUT)
        row(name, what, folder, res, time.perf_counter() - t0)
    folder = tmp / "sigterm"
    folder.mkdir()
    status, stopped, rest, err, ranks = sigterm_run(folder)
    row("SIGTERM mid-run", "kill -TERM to mpirun's group 1 s into the assembly of n_front 384", folder, None,
        stopped, status=status, lines=err, extra=" to stop")
    t0 = time.perf_counter()
    res = run_mpi(2, [str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"), "--set", "mesh.n_front=64",
                      "--set", f"output.path={folder / 'result.h5'}"], timeout=RUN_TIMEOUT, cwd=folder)
    row("re-run after SIGTERM", "same output path, n_front 64", folder, res, time.perf_counter() - t0)
    return rows


def replace_table(text, tag, table):
    """`text` with the table between <!-- tag:start --> and <!-- tag:end --> replaced."""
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
    text = replace_table(text, "bad-inputs", "\n".join(
        ["| case | what was wrong | exit | the one stderr line | wall |", "|---|---|---|---|---|", *bad]))
    text = replace_table(text, "faults", "\n".join(
        ["| fault | how injected | exit (mpirun) | bie_mpi lines on stderr | final file / temporaries | wall |",
         "|---|---|---|---|---|---|", *fault]))
    doc.write_text(text)
    import silent_runs                       # the table of "No silent wrong results" (issue 17)
    silent_runs.write_docs()


if __name__ == "__main__":
    write_docs()
