"""postprocess/compare_sweeps.py on two small merged-format files with known differences."""
import h5py
import numpy as np

from mpi_util import REPO_ROOT, python_executable, run_command

SCRIPT = REPO_ROOT / "postprocess" / "compare_sweeps.py"
# The script prints 3 decimals of a percentage.
PRINT_TOL = 1e-3


def _merged(path, curves):
    """curves: {(a/b, label): (k2a, K_II ratio, K_III ratio)} as /curves/a_over_b=X/label/..."""
    with h5py.File(path, "w") as f:
        for (ab, label), (k2a, kii, kiii) in curves.items():
            g = f.create_group(f"curves/a_over_b={ab:g}/{label}")
            g["k2a"], g["KII_over_static_beta0"], g["KIII_over_static_beta90"] = k2a, kii, kiii
    return path


def _run(*args):
    return run_command([python_executable(), str(SCRIPT), *map(str, args)], timeout=60, cwd=REPO_ROOT)


def test_largest_difference_and_where(tmp_path):
    k2a = np.round(np.arange(0, 6.01, 0.5), 10)
    base = 1.0 + 0.1 * k2a
    bump = np.where(k2a == 5.0, 1.02, np.where(k2a == 2.0, 1.005, 1.0))   # +2 % at 5, +0.5 % at 2
    a = _merged(tmp_path / "a.h5", {(1, "no_contact"): (k2a, base, base), (2, "k_tau=0.3"): (k2a, base, base)})
    b = _merged(tmp_path / "b.h5", {(1, "no_contact"): (k2a[::2], (base * bump)[::2], base[::2]),
                                    (2, "k_tau=0.3"): (k2a, base, base * 0.99)})
    res = _run(a, b)
    assert res.returncode == 0, res.stderr
    rows = {tuple(line.split()[:3]): [float(x) for x in line.split()[3:]] for line in res.stdout.splitlines()[1:]}
    worst, at, low, n = rows[("1", "no_contact", "K_II(0)")]
    assert abs(worst - 2.0) < PRINT_TOL and at == 5.0 and abs(low - 0.5) < PRINT_TOL and n == 7
    assert rows[("1", "no_contact", "K_III(90)")][0] < PRINT_TOL
    assert abs(rows[("2", "k_tau=0.3", "K_III(90)")][0] - 1.0) < PRINT_TOL


def test_bad_input_one_line_exit_2(tmp_path):
    res = _run(tmp_path / "missing.h5", tmp_path / "missing.h5")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0 and "no such file" in res.stderr
    k2a = np.array([0.0, 1.0])
    a = _merged(tmp_path / "a.h5", {(1, "no_contact"): (k2a, k2a + 1, k2a + 1)})
    b = _merged(tmp_path / "b.h5", {(2, "no_contact"): (k2a, k2a + 1, k2a + 1)})
    res = _run(a, b)
    assert res.returncode == 2 and "share no curve" in res.stderr
