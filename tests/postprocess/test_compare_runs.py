"""postprocess/compare_runs.py on small files in the layout of `python -m bie_mpi`'s output: exit 0 within
--tol, 1 when a dataset or SIF attribute differs (or is missing or reshaped), 2 on bad input."""
import h5py
import numpy as np
import pytest

from mpi_util import REPO_ROOT, python_executable, run_command

SCRIPT = REPO_ROOT / "postprocess" / "compare_runs.py"
# The script prints each relative difference with 3 decimals in e-format (%.3e): 5e-4 relative.
PRINT_TOL = 5e-4
DEFAULT_TOL = 1e-12
N, M = 6, 4


def _output(path, du_scale=1.0, kii_scale=1.0, beta0=1.1425, total=2.0, drop=(), extra=None, nan_at=0):
    """A no-contact result file (mesh, solution, sif with its attrs, timing), values changed as asked."""
    rng = np.random.default_rng(0)
    du = (rng.normal(size=(N, 2)) + 1j * rng.normal(size=(N, 2))) * du_scale
    kii = np.array([1.2 + 0.1j, 1.0 + 0.2j, 0.6 + 0.1j, 0.1j]) * kii_scale
    ratio = np.abs(kii) / np.array([1.0, 0.9, 0.5, 1.0])
    ratio[nan_at] = np.nan                                   # K_static = 0 there
    data = {"mesh/centroids": rng.uniform(size=(N, 2)), "mesh/areas": np.full(N, 0.13),
            "solution/du": du, "sif/beta_deg": np.array([11.25, 33.75, 56.25, 78.75]), "sif/KII": kii,
            "sif/KII_over_static": ratio, **(extra or {})}
    with h5py.File(path, "w") as f:
        f.attrs["case"] = "load: {k2a: 1.0}\n"
        for name, value in data.items():
            if name not in drop:
                f.create_dataset(name, data=value)
        f["sif"].attrs.update({"KII_max_over_static_beta0": beta0, "method": "tip"})
        f.create_group("timing").attrs["total"] = total
    return path


def _run(a, b, *opts):
    res = run_command([python_executable(), str(SCRIPT), str(a), str(b), *opts], timeout=60, cwd=REPO_ROOT)
    rows = {}
    for line in res.stdout.splitlines()[:-1]:
        name, value = line.split(None, 1)
        rows[name] = None if value == "missing or reshaped" else float(value)
    return res, rows


def test_identical_files(tmp_path):
    a = _output(tmp_path / "a.h5")
    res, rows = _run(a, _output(tmp_path / "b.h5"))
    assert res.returncode == 0, res.stderr
    assert set(rows) == {"mesh/areas", "mesh/centroids", "solution/du", "sif/beta_deg", "sif/KII",
                         "sif/KII_over_static", "sif@KII_max_over_static_beta0"}   # no timing, no strings
    assert all(v == 0.0 for v in rows.values()), rows
    assert res.stdout.splitlines()[-1] == f"compare_runs: largest relative difference 0.000e+00 (tolerance {DEFAULT_TOL:g})"


def test_timings_and_datasets_only_in_b_are_not_compared(tmp_path):
    a = _output(tmp_path / "a.h5")
    b = _output(tmp_path / "b.h5", total=99.0, extra={"sif/KIII": np.ones(M)})
    res, rows = _run(a, b)
    assert res.returncode == 0, res.stdout
    assert "sif/KIII" not in rows and not any(k.startswith("timing") for k in rows)


@pytest.mark.parametrize("rel", [1e-13, 3e-7])
def test_relative_difference_against_tol(tmp_path, rel):
    """max|B − A| / max|A| per dataset: a uniform relative change shows as itself; the exit status is
    0 up to --tol and 1 beyond it."""
    a = _output(tmp_path / "a.h5")
    b = _output(tmp_path / "b.h5", du_scale=1 + rel)
    res, rows = _run(a, b)
    assert rows["solution/du"] == pytest.approx(rel, rel=PRINT_TOL)
    assert all(v == 0.0 for k, v in rows.items() if k != "solution/du"), rows
    assert res.returncode == (0 if rel <= DEFAULT_TOL else 1)
    assert _run(a, b, "--tol", f"{rel / 10:g}")[0].returncode == 1
    assert _run(a, b, "--tol", f"{rel * 10:g}")[0].returncode == 0


def test_sif_attribute_differs(tmp_path):
    a = _output(tmp_path / "a.h5")
    res, rows = _run(a, _output(tmp_path / "b.h5", beta0=1.1425 * (1 + 1e-6)))
    assert res.returncode == 1
    assert rows["sif@KII_max_over_static_beta0"] == pytest.approx(1e-6, rel=PRINT_TOL)


@pytest.mark.parametrize("change", ["missing", "reshaped"])
def test_missing_or_reshaped_dataset(tmp_path, change):
    a = _output(tmp_path / "a.h5")
    if change == "missing":
        b = _output(tmp_path / "b.h5", drop=("sif/KII",))
    else:
        b = _output(tmp_path / "b.h5", drop=("mesh/areas",), extra={"mesh/areas": np.full((N, 1), 0.13)})
    res, rows = _run(a, b)
    name = "sif/KII" if change == "missing" else "mesh/areas"
    assert res.returncode == 1
    assert rows[name] is None and "largest relative difference inf" in res.stdout.splitlines()[-1]


def test_nan_where_a_has_none_differs(tmp_path):
    """NaN at the same places (K_static = 0) compare equal; NaN moved is an infinite difference."""
    a = _output(tmp_path / "a.h5")
    res, rows = _run(a, _output(tmp_path / "b.h5", nan_at=2))
    assert res.returncode == 1 and rows["sif/KII_over_static"] == np.inf


def test_bad_input_one_line_exit_2(tmp_path):
    a = _output(tmp_path / "a.h5")
    not_h5 = tmp_path / "text.h5"
    not_h5.write_text("not HDF5")
    for b, needle in ((tmp_path / "missing.h5", "no such file"), (not_h5, "not an HDF5 file")):
        res, _ = _run(a, b)
        assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
        assert needle in res.stderr and str(b) in res.stderr and "Traceback" not in res.stderr
    res, _ = _run(a, a, "--tol", "tight")
    assert res.returncode == 2 and "--tol" in res.stderr


def test_hdf5_without_sif_is_bad_input(tmp_path):
    """An HDF5 file that is not an output of python -m bie_mpi (no /sif), as A or as B: one line, exit 2."""
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.create_dataset("x", data=[1.0])
    a = _output(tmp_path / "a.h5")
    for pair in ((a, other), (other, a)):
        res, _ = _run(*pair)
        assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
        assert "no /sif group" in res.stderr and str(other) in res.stderr and "Traceback" not in res.stderr
