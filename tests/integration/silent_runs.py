"""What the "No silent wrong results" tests share (issue 17; tests/integration/test_no_silent_cli.py,
test_sweep_refusals.py): inputs that once ran, or hung, or read other values than were written, and now
end in one line and a documented exit status, for `python -m bie_mpi` and `python -m bie_mpi.sweep`;
and the generator of docs/reliability.md's table of them.

`python tests/integration/silent_runs.py` runs every case and rewrites that table from what it saw
(reliability_runs.py does the same for the older tables and calls this one too).
"""
import sys
import time
from pathlib import Path

if __name__ == "__main__":  # run as a script: mpi_util is one folder up
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import yaml  # noqa: E402

from mpi_util import REPO_ROOT, mpi_env, mpirun_executable, python_executable, run_command, run_mpi  # noqa: E402

# Refused input exits before any numerics (~2 s on 2 ranks here, 0.3 s for a sweep command); a solve
# refused after PETSc started takes ~3 s. Under load (the whole suite, four at a time) 60 s is ample.
TIMEOUT = 60
# The inputs that cost the old reader minutes and gigabytes (alias bomb, 32 MB file, a range of
# millions of points) must be refused within this [s].
FAST = 10.0
GOOD = ("material: {E: 200.0e9, nu: 0.25, rho: 7800.0}\ncrack: {a: 1.0, b: 1.0}\n"
        "load: {k2a: 1.0}\nmesh: {n_front: 64}\n")
CONTACT = "contact: {friction: 0.3, normal_pressure: 1.0, harmonics: 4}\n"
NESTED_DUP = "material:\n  E: 200.0e9\n  nu: 0.25\n  rho: 7800.0\n  E: 100.0e9\n" + GOOD.split("\n", 1)[1]
# mpirun's own lines around a failed job (banners, "Primary job", the failing process); everything
# else on stderr must be the one line.
MPIRUN_NOISE = ("-", "mpirun", "Primary job", "Process name", "Exit code", "MPI_ABORT", "a non-zero exit code",
                "the job to be terminated", "terminated normally", "process rank", "NOTE:", "You may or may not")


def bomb(levels=9):
    """The "billion laughs" document: level i a list of 9 aliases of level i − 1 (9^9 strings walked)."""
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def _file(folder, name, text):
    path = Path(folder) / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


def _big_comment_file(folder):
    path = Path(folder) / "big.yaml"
    with open(path, "w") as fh:               # 32 MB, comments only
        line = "#" + "x" * 1022 + "\n"
        fh.write(line * (32 * 1024))
    return str(path)


def cli_cases(folder):
    """name -> (argv of `python -m bie_mpi`, exit status, fragment of the one line, what was given, fast).
    Each argv writes (if anything) to folder/out.h5."""
    ok = _file(folder, "ok.yaml", GOOD)
    s = lambda *kv: [ok] + [x for item in kv for x in ("--set", item)]  # noqa: E731
    return {
        "duplicate key, top level": ([_file(folder, "dup.yaml", GOOD + "load: {k2a: 2.0}\n")], 2,
                                     "key 'load' appears twice, at lines 3 and 5 (which one is meant?)",
                                     "`load:` twice", False),
        "duplicate key, nested": ([_file(folder, "dupn.yaml", NESTED_DUP)], 2,
                                  "key 'E' appears twice, at lines 2 and 5 (which one is meant?)",
                                  "`E:` twice under `material:`", False),
        "duplicate key in --set": (s("solver={near_factor: 3.0, near_factor: 2.0}"), 2,
                                   "key 'near_factor' appears twice", "`--set 'solver={near_factor: 3.0, "
                                   "near_factor: 2.0}'`", False),
        "inexact solve": (s() + ["-ksp_type", "gmres", "-pc_type", "jacobi", "-ksp_rtol", "1e-3"], 1,
                          "> 1e-09 (gmres/jacobi)", "`-ksp_type gmres -pc_type jacobi -ksp_rtol 1e-3`", False),
        "inexact solve, friction": ([_file(folder, "fr.yaml", GOOD + CONTACT), "-ksp_type", "gmres", "-pc_type", "jacobi",
                                     "-ksp_rtol", "1e-3"], 1, "harmonic k = 1: linear solve residual",
                                    "the same options on a contact case (each harmonic's solve)", False),
        "solver gives up": (s() + ["-ksp_type", "gmres", "-pc_type", "jacobi", "-ksp_max_it", "5"], 1,
                            "PETSc KSP failed to solve (converged reason -3, gmres/jacobi)",
                            "`-ksp_type gmres -pc_type jacobi -ksp_max_it 5`", False),
        "options file missing": (s() + ["-options_file", "/nonexistent"], 2,
                                 "PETSc option -options_file '/nonexistent': no such readable file",
                                 "`-options_file /nonexistent`", False),
        "alias bomb": ([_file(folder, "bomb.yaml", bomb())], 2, "anchor or alias at line 1: not supported",
                       "9 levels of 9 aliases (648 bytes)", True),
        "merge key": ([_file(folder, "merge.yaml", GOOD + "solver:\n  <<: {near_factor: 2.0}\n")], 2,
                      "merge key '<<' at line 6: not supported", "`<<:` in a section", False),
        "32 MB file": ([_big_comment_file(folder)], 2, "larger than 256 kB: not a case file",
                       "32 MB of comment lines", True),
        "1:04 is text": (s("load.k2a=1:04"), 2, "load.k2a = '1:04': must be float", "`k2a: 1:04` (YAML 1.1: 64)",
                         False),
        "yes is text": (s("solver.symmetry=yes"), 2, "solver.symmetry = 'yes': must be quarter | full",
                        "`symmetry: yes` (YAML 1.1: true)", False),
        "E = 1e-320": (s("material.E=1e-320"), 2, "material.E = 1e-320: must be a Young's modulus in [1e-30, 1e+30]",
                       "a subnormal modulus", False),
        "rho = 1e-320": (s("material.rho=1e-320"), 2, "material.rho = 1e-320: must be a density in [1e-30, 1e+30]",
                         "a subnormal density", False),
        "a = 1e200": (s("crack.a=1e200", "crack.b=1e200"), 2, "crack.a = 1e+200: must be the semi-axis along x1 in "
                      "[1e-30, 1e+30]", "a crack of 1e200 m (a² overflows)", False),
        "tau = 1e308": (s("load.tau=1e308"), 2, "load.tau = 1e+308: must be the shear traction amplitude on the "
                        "faces in [1e-30, 1e+30]", "a load at the float limit", False),
        "q_n = 1e308": ([_file(folder, "qn.yaml", GOOD + CONTACT.replace("normal_pressure: 1.0", "normal_pressure: 1e308"))],
                        2, "contact.normal_pressure = 1e+308: must be the constant pressure q_n pressing the faces in "
                        "[1e-30, 1e+30]", "a pressure at the float limit", False),
    }


def own_lines(stderr):
    """The lines of stderr that are not mpirun's own."""
    return [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith(MPIRUN_NOISE)
            and not any(n in ln for n in MPIRUN_NOISE[1:])]


def run_cli(folder, argv, timeout=TIMEOUT):
    """`mpirun -n 2 python -m bie_mpi ARGV --set output.path=folder/out.h5`: (result, seconds)."""
    argv = [*argv, "--set", f"output.path={Path(folder) / 'out.h5'}"]
    t0 = time.perf_counter()
    res = run_mpi(2, argv, timeout=timeout, cwd=folder)
    return res, time.perf_counter() - t0


def usage_and_error(res):
    """(argparse's usage lines, the rest) of a sweep command's stderr: argparse prints its usage block
    (`usage: ...` and its indented continuation lines) before the one error line."""
    lines = own_lines(res.stderr)
    usage = [ln for ln in lines if ln.startswith("usage:") or ln.startswith(" ")]
    return usage, [ln for ln in lines if ln not in usage]


# --- sweep specs refused before any task runs -------------------------------------------------------

TINY_VARY = {"mesh.n_front": [96], "mesh.band_rings": [2], "solver.sif_rows": [2], "contact.harmonics": [4]}


def _spec(folder, body=None, text=None):
    """folder/spec.yaml from a mapping (base: the penny) or verbatim `text`."""
    if text is None:
        text = yaml.safe_dump({"base": str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"), "output": "out", **body},
                              sort_keys=False)
    return _file(folder, "spec.yaml", text)


def _sweep_specs():
    """name -> (spec mapping or verbatim text, arguments, exit, fragment of the error line, what, fast)."""
    base = str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml")
    ok = lambda **kw: {"vary": {"load.k2a": [0.0, 1.0], **TINY_VARY}, "friction": [None, 0.3],  # noqa: E731
                       "contact": {"normal_pressure": 1.0}, **kw}
    cases = {
        "spec: duplicate key, top level": (f"base: {base}\nvary: {{load.k2a: [0.0]}}\nfriction: [null]\n"
                                           f"vary: {{load.k2a: [1.0]}}\n", ["run"], 2,
                                           "key 'vary' appears twice, at lines 2 and 4", "`vary:` twice", False),
        "spec: duplicate key, nested": (f"base: {base}\nvary:\n  load.k2a: [0.0, 1.0]\n  load.k2a: [2.0]\n"
                                        f"friction: [null]\n", ["run"], 2,
                                        "key 'load.k2a' appears twice, at lines 3 and 4", "`load.k2a` twice under vary",
                                        False),
        "spec: alias": (f"base: {base}\nvary: {{load.k2a: &k [0.0], crack.b: *k}}\n", ["run"], 2,
                        "anchor or alias at line 2", "`&k` / `*k`", False),
        "range of millions of points": (ok(vary={"load.k2a": {"start": 0.0, "stop": 6.0, "step": 1e-6}}), ["run"], 2,
                                        "vary.load.k2a: 6e+06 values from start, stop, step; at most 10000",
                                        "`load.k2a: {start: 0, stop: 6, step: 1e-6}`", True),
        "millions of tasks": (ok(vary={"load.k2a": {"start": 0.0, "stop": 9.99, "step": 0.001},
                                       "crack.b": {"start": 0.1, "stop": 1.0, "step": 0.001}}), ["run"], 2,
                              "vary gives 9001891 tasks; at most 100000", "9991 x 901 values", True),
        "--jobs 0": (ok(), ["run", "--jobs", "0"], 2, "argument --jobs: '0': must be a whole number in 1..4096",
                     "`sweep run --jobs 0`", False),
        "--ranks 0": (ok(), ["run", "--ranks", "0"], 2, "argument --ranks: '0': must be a whole number in 1..4096",
                      "`sweep run --ranks 0`", False),
        "friction without pressure": (ok(contact={}), ["run"], 2,
                                      "contact.normal_pressure: required with friction values",
                                      "friction values, no normal_pressure (was q_n = 1 silently)", False),
        "vary contact.friction": (ok(vary={"contact.friction": [0.1, 0.2]}), ["run"], 2,
                                  "vary.contact.friction: cannot be varied (list the values under friction:)",
                                  "kτ under vary", False),
        "vary output.path": (ok(vary={"output.path": ["a.h5"]}), ["run"], 2,
                             "vary.output.path: cannot be varied (the task files are named by the sweep)",
                             "output.path under vary", False),
        "unrunnable task": (ok(vary={"load.k2a": [1.0, 40.0], **TINY_VARY}), ["run"], 2,
                            "task 1 (load.k2a = 40): the first harmonic has 2.0 elements per wavelength < "
                            "contact.min_ppw = 10", "k2a = 40 on n_front 96 with null and kτ (its task would fail when it ran)", False),
    }
    return cases


def sweep_case_names():
    return list(_sweep_specs())


def sweep_cases(folder):
    """name -> (argv of `python -m bie_mpi.sweep`, exit, fragment of the error line, what was given, fast);
    each spec in its own folder under `folder`."""
    out = {}
    for name, (body, args, status, fragment, what, fast) in _sweep_specs().items():
        sub = Path(folder) / f"s{len(out):02d}"
        sub.mkdir(parents=True, exist_ok=True)
        spec = _spec(sub, text=body) if isinstance(body, str) else _spec(sub, body)
        out[name] = ([args[0], spec, *args[1:]], status, fragment, what, fast)
    return out


def sweep_env():
    return mpi_env("complex", {"BIE_MPIRUN": mpirun_executable() or "mpirun"})


def run_sweep_cmd(argv, cwd, timeout=TIMEOUT):
    """`python -m bie_mpi.sweep ARGV`: (result, seconds)."""
    t0 = time.perf_counter()
    res = run_command([python_executable(), "-m", "bie_mpi.sweep", *map(str, argv)], env=sweep_env(),
                      timeout=timeout, cwd=cwd)
    return res, time.perf_counter() - t0


# --- the docs table ---------------------------------------------------------------------------------

def _rows(tmp):
    rows = []
    for name in cli_cases(tmp):
        folder = tmp / f"c{len(rows):02d}"
        folder.mkdir()
        argv, _status, _frag, what, _fast = cli_cases(folder)[name]
        res, took = run_cli(folder, argv)
        line = (own_lines(res.stderr) or ["(nothing)"])[-1]
        rows.append(f"| `bie_mpi` | {name} | {what} | {res.returncode} | `{_cell(line)}` | {took:.1f} s |")
    for name, (argv, _status, _frag, what, _fast) in sweep_cases(tmp / "sweep").items():
        res, took = run_sweep_cmd(argv, cwd=tmp)
        line = (own_lines(res.stderr) or ["(nothing)"])[-1]
        rows.append(f"| `bie_mpi.sweep {argv[0]}` | {name} | {what} | {res.returncode} | `{_cell(line)}` | {took:.1f} s |")
    return [r.replace(str(tmp), "/tmp/T") for r in rows]


def _cell(text):
    """A table cell's text with its pipes escaped (`||Sx - b||`, `quarter | full`)."""
    return text.replace("|", "\\|")


def write_docs():
    import tempfile
    from reliability_runs import replace_table
    with tempfile.TemporaryDirectory() as d:
        rows = _rows(Path(d))
    doc = REPO_ROOT / "docs" / "reliability.md"
    doc.write_text(replace_table(doc.read_text(), "no-silent", "\n".join(
        ["| command | case | what was given | exit | the one stderr line (last line) | wall |",
         "|---|---|---|---|---|---|", *rows])))


# --- merged sweep files ---------------------------------------------------------------------------------

CURVE_DATA = ("k2a", "KII_over_static_beta0", "KIII_over_static_beta90", "task", "converged")


def merged_curves(path):
    """{curve path/dataset: array} of a merged sweep file's curve datasets."""
    import h5py
    out = {}
    with h5py.File(path, "r") as f:
        f["curves"].visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset)
                               and name.rsplit("/", 1)[-1] in CURVE_DATA else None)
    return out


if __name__ == "__main__":
    write_docs()
