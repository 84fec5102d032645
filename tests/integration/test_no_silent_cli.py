"""`python -m bie_mpi` under mpirun (issue 17, "No silent wrong results"): strict YAML, every solve checked,
bounded magnitudes, one run per output path, a full disk. Each input ends in one line on stderr (mpirun's
own lines aside) and its documented exit status, within a bounded time, and leaves no output file
(docs/reliability.md, "No silent wrong results"; silent_runs.py holds the cases)."""
import concurrent.futures
import os
import signal
import subprocess
import time

import h5py
import pytest
import yaml

from mpi_util import has_mpirun, has_scalar, mpi_env, mpirun_executable, python_executable, skip_reason
from silent_runs import FAST, GOOD, TIMEOUT, cli_cases, own_lines, run_cli
from tmpfs_util import tiny_tmpfs

pytestmark = [pytest.mark.mpi, pytest.mark.skipif(not has_mpirun(), reason="mpirun not found"),
              pytest.mark.skipif(not has_scalar("complex"), reason=skip_reason("complex"))]

# The run the second one collides with: n_front 384 takes 20-60 s on 2 ranks here.
LONG = ["--set", "mesh.n_front=384"]
STOP_TIMEOUT = 30


def check_one_line(name, res, status, fragment, folder):
    lines = own_lines(res.stderr)
    assert res.returncode == status, f"{name}: exit {res.returncode}\n{res.stderr}"
    assert len(lines) == 1 and lines[0].startswith("bie_mpi: error: "), f"{name}: {res.stderr}"
    assert fragment in lines[0], f"{name}: {lines[0]!r} lacks {fragment!r}"
    assert "Traceback" not in res.stderr, name
    assert not (folder / "out.h5").exists() and not list(folder.glob("out.h5.*")), f"{name}: {os.listdir(folder)}"
    return lines[0]


def test_refused_inputs_one_line_each(tmp_path):
    """17 inputs, three at a time: duplicate keys (top level, nested, --set), an inexact solve (without
    and with contact) and a KSP that gives up (exit 1), a missing -options_file, the alias bomb and a
    32 MB file (both within FAST s), a merge key, 1:04 and yes (text), magnitudes beyond [1e-30, 1e30]
    (exit 2)."""
    cases = {}
    for name in cli_cases(tmp_path):
        folder = tmp_path / f"c{len(cases):02d}"
        folder.mkdir()
        cases[name] = (folder, *cli_cases(folder)[name])
    with concurrent.futures.ThreadPoolExecutor(max_workers=3) as pool:
        futures = {name: pool.submit(run_cli, c[0], c[1]) for name, c in cases.items()}
        results = {name: f.result() for name, f in futures.items()}
    failures = []
    for name, (folder, _argv, status, fragment, _what, fast) in cases.items():
        res, took = results[name]
        try:
            check_one_line(name, res, status, fragment, folder)
            assert took < (FAST if fast else TIMEOUT), f"{name}: {took:.1f} s"
        except AssertionError as exc:
            failures.append(str(exc))
    assert not failures, "\n".join(failures)


def test_leading_zero_is_decimal_and_the_run_records_it(tmp_path):
    """rho: 07700 is 7700 kg/m^3 (YAML 1.1 read it as the octal 4032): the run goes and records 7700."""
    case = tmp_path / "c.yaml"
    case.write_text(GOOD.replace("rho: 7800.0", "rho: 07700"))
    res, _ = run_cli(tmp_path, [str(case)])
    assert res.returncode == 0, res.stderr
    with h5py.File(tmp_path / "out.h5", "r") as f:
        assert yaml.safe_load(f.attrs["case"])["material"]["rho"] == 7700.0


def _start_long(tmp_path, out):
    """The long run on `out`, started; returns once it reports its elements (its claim is made by then)."""
    case = tmp_path / "ok.yaml"
    case.write_text(GOOD)
    cmd = [mpirun_executable(), "-n", "2", "--oversubscribe", python_executable(), "-m", "bie_mpi", str(case),
           *LONG, "--set", f"output.path={out}"]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=mpi_env(), cwd=tmp_path, start_new_session=True)
    deadline = time.monotonic() + TIMEOUT
    for line in proc.stdout:
        if "elements" in line or time.monotonic() > deadline:
            break
    return proc


def test_second_run_on_a_claimed_output_is_refused(tmp_path):
    """While one run writes out.h5, a second on the same output.path is refused (exit 2, naming the first
    run's PID); after the first is stopped its claim is gone and a third run writes the file."""
    out = tmp_path / "out.h5"
    first = _start_long(tmp_path, out)
    try:
        assert first.poll() is None, first.stderr.read()
        pid = int((tmp_path / "out.h5.lock").read_text())
        res, took = run_cli(tmp_path, [str(tmp_path / "ok.yaml")])
        line = check_one_line("second run", res, 2, f"another run (PID {pid}) is writing it", tmp_path / "none")
        assert line == (f"bie_mpi: error: output.path = {str(out)!r}: another run (PID {pid}) is writing it; "
                        f"wait for it or choose another path"), line
        assert took < TIMEOUT and first.poll() is None
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGTERM)
        first.communicate(timeout=STOP_TIMEOUT)
    assert not out.exists() and not (tmp_path / "out.h5.lock").exists()
    res, _ = run_cli(tmp_path, [str(tmp_path / "ok.yaml")])
    assert res.returncode == 0 and out.is_file(), res.stderr
    assert not (tmp_path / "out.h5.lock").exists()


def test_dead_runs_claim_is_taken_over(tmp_path):
    dead = subprocess.Popen(["true"])
    dead.wait()
    (tmp_path / "out.h5.lock").write_text(str(dead.pid))
    case = tmp_path / "ok.yaml"
    case.write_text(GOOD)
    res, _ = run_cli(tmp_path, [str(case)])
    assert res.returncode == 0 and (tmp_path / "out.h5").is_file(), res.stderr
    assert not (tmp_path / "out.h5.lock").exists()


def test_full_disk_is_one_line_exit_1(tmp_path):
    """output.path on a 16 kB tmpfs (the result is ~27 kB): the run solves, the write fails: one line,
    exit 1, nothing on the disk (no file, no temporary, no lock)."""
    case = tmp_path / "ok.yaml"
    case.write_text(GOOD)
    with tiny_tmpfs(tmp_path / "disk", size="16k") as disk:
        res, took = run_cli(disk, [str(case)])
        line = check_one_line("full disk", res, 1, "cannot be written (No space left on device); no output written",
                              tmp_path / "disk")
        assert line == (f"bie_mpi: error: output {os.path.join(disk, 'out.h5')!r}: cannot be written "
                        f"(No space left on device); no output written")
        assert os.listdir(disk) == [] and took < TIMEOUT
