"""postprocess/check_bars.py: a small merged-format file with known bars against reference files."""
import json

import h5py
import numpy as np

from mpi_util import REPO_ROOT, python_executable, run_command

SCRIPT = REPO_ROOT / "postprocess" / "check_bars.py"


def _merged(path):
    """a/b 1 and 2, kτ 0.3: R = 0.8 ± 0.004 at every k2a 0, 0.1, …, 2 (the grid summed in floating point)."""
    k2a = np.cumsum(np.full(21, 0.1)) - 0.1
    with h5py.File(path, "w") as f:
        for ab in ("1", "2"):
            g = f.create_group(f"curves/a_over_b={ab}/k_tau=0.3")
            g["k2a"], g["KII_over_static_beta0"], g["KIII_over_static_beta90"] = k2a, np.full(21, 0.8), np.full(21, -0.8)
            g["KII_over_static_beta0_error"] = g["KIII_over_static_beta90_error"] = np.full(21, 0.004)
    return path


def _references(path, runs):
    """An error_check file: runs of (b, g, k2a, R_ref of K_II, R_ref of K_III)."""
    path.write_text(json.dumps({"runs": [
        {"b": b, "g": g, "k2a": k2a, "KII_max_over_static_beta0": {"R_ref": r2}, "KIII_max_over_static_beta90": {"R_ref": r3}}
        for b, g, k2a, r2, r3 in runs]}))
    return path


def _run(*args):
    return run_command([python_executable(), str(SCRIPT), *map(str, args)], timeout=60, cwd=REPO_ROOT)


def test_within_and_outside_counted(tmp_path):
    merged = _merged(tmp_path / "m.h5")
    inside = _references(tmp_path / "in.json", [(1.0, 0.3, 1.0, 0.803, 0.799), (0.5, 0.3, 0.7, 0.797, 0.8)])
    res = _run(merged, inside)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[-1].startswith("4 of 4 within") and "0.00-0.75" in lines[-1]
    assert [line.split()[:3] for line in lines[1:-1]] == [["1", "0.3", "1"]] * 2 + [["2", "0.3", "0.7"]] * 2
    # a point of the second file the first already holds is read from the first; one outside its bar: exit 1
    outside = _references(tmp_path / "out.json", [(1.0, 0.3, 1.0, 0.9, 0.9), (1.0, 0.3, 2.0, 0.805, 0.8)])
    res = _run(merged, inside, outside)
    assert res.returncode == 1 and res.stdout.splitlines()[-1].startswith("5 of 6 within")
    assert "NO" in [line.split()[-1] for line in res.stdout.splitlines()[1:-1]]
    # friction values and points the sweep does not hold are not compared
    res = _run(merged, _references(tmp_path / "none.json", [(1.0, 0.02, 1.0, 0.8, 0.8), (1.0, 0.3, 2.05, 0.8, 0.8)]))
    assert res.returncode == 2 and "holds none of the reference points" in res.stderr


def test_bad_input_one_line_exit_2(tmp_path):
    res = _run(tmp_path / "missing.h5", tmp_path / "missing.json")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0
    (tmp_path / "bad.json").write_text("[1, 2]")
    res = _run(_merged(tmp_path / "m.h5"), tmp_path / "bad.json")
    assert res.returncode == 2 and "not an error_check result file" in res.stderr
