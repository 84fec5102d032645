"""postprocess/error_bars.py on a small merged-format file with known bars."""
import h5py
import numpy as np

from mpi_util import REPO_ROOT, python_executable, run_command

SCRIPT = REPO_ROOT / "postprocess" / "error_bars.py"
# The script prints 3 decimals of a percentage.
PRINT_TOL = 1e-3


def _merged(path, with_bars=True):
    k2a = np.round(np.arange(0, 2.01, 0.1), 10)          # 21 points
    R = np.full_like(k2a, 0.8)
    rel = np.where((k2a > 0.95) & (k2a < 1.25), 0.01, 0.002)   # 1 % at 1.0-1.2, 0.2 % elsewhere
    rel[0] = np.nan                                             # k2a = 0: no estimate
    with h5py.File(path, "w") as f:
        g = f.create_group("curves/a_over_b=1/no_contact")
        g["k2a"], g["KII_over_static_beta0"], g["KIII_over_static_beta90"] = k2a, R, R
        g = f.create_group("curves/a_over_b=1/k_tau=0.3")
        g["k2a"], g["KII_over_static_beta0"], g["KIII_over_static_beta90"] = k2a, R, R
        if with_bars:
            g["KII_over_static_beta0_error"], g["KIII_over_static_beta90_error"] = rel * R, 0.5 * rel * R
    return path


def _run(*args):
    return run_command([python_executable(), str(SCRIPT), *map(str, args)], timeout=60, cwd=REPO_ROOT)


def test_bars_counted_and_located(tmp_path):
    res = _run(_merged(tmp_path / "m.h5"))
    assert res.returncode == 0, res.stderr
    rows = {tuple(line.split()[:3]): line.split()[3:] for line in res.stdout.splitlines()[1:]}
    assert set(rows) == {("1", "k_tau=0.3", "K_II(0)"), ("1", "k_tau=0.3", "K_III(90)")}   # no_contact has no bars
    med, worst, at, within, beyond = rows[("1", "k_tau=0.3", "K_II(0)")]
    assert abs(float(med) - 0.2) < PRINT_TOL and abs(float(worst) - 1.0) < PRINT_TOL and float(at) == 1.0
    assert within == "17/20" and beyond == "1-1.2"
    assert rows[("1", "k_tau=0.3", "K_III(90)")][3] == "20/20"
    res = _run(tmp_path / "m.h5", "--limit", "0.15")
    assert [line.split()[6] for line in res.stdout.splitlines()[1:]] == ["0/20", "17/20"]


def test_bad_input_one_line_exit_2(tmp_path):
    res = _run(tmp_path / "missing.h5")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0 and "no such file" in res.stderr
    res = _run(_merged(tmp_path / "m.h5", with_bars=False))
    assert res.returncode == 2 and "no curve has error bars" in res.stderr
    res = _run(tmp_path / "m.h5", "--limit", "0")
    assert res.returncode == 2 and "--limit" in res.stderr
