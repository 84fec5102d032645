"""The files the commands write, opened with xarray (engine h5netcdf): a friction run of
`python -m bie_mpi` on 2 ranks (every group, named dims, no phony dimension), a sweep's task files
(<label>/sif) and its merged file (each curve indexed by k2a, with units)."""
import h5py
import numpy as np
import pytest

from mpi_util import REPO_ROOT, has_mpirun, run_mpi
from sweep_runs import SWEEP_TIMEOUT, TINY, needs_complex, ok, run_sweep, task_files, write_spec

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")
pytestmark = [pytest.mark.mpi, needs_complex, pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")]

FRICTION = REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml"
SMALL = ["--set", "mesh.n_front=64", "--set", "contact.harmonics=4"]
RUN_TIMEOUT = 300
# Each group of a friction run: {variable: dims} of its main arrays.
MAIN = {
    "mesh": {"centroids": ("element", "component"), "areas": ("element",)},
    "solution": {"du_hat": ("order", "element", "component")},
    "time": {"slip": ("time", "element", "component"), "traction": ("time", "element", "component")},
    "sif": {"KII_hat": ("order", "beta"), "KII_t": ("time", "beta"), "KII_over_static": ("beta",)},
    "convergence": {"history": ("iteration",)},
}
LABELS = ("no_contact", "k_tau=0.02", "k_tau=0.3")


def _open(path, group):
    return xr.open_dataset(path, group=group, engine="h5netcdf")


def test_friction_run_opens_labelled(tmp_path):
    out = tmp_path / "f.h5"
    res = run_mpi(2, [FRICTION, *SMALL, "--set", f"output.path={out}"], timeout=RUN_TIMEOUT, cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    for group, main in MAIN.items():
        with _open(out, group) as ds:
            assert not [d for d in ds.dims if d.startswith("phony_dim")], group
            for name, dims in main.items():
                assert ds[name].dims == dims and ds[name].attrs["units"], (group, name)
    with _open(out, "sif") as sif:
        assert {"beta_deg", "orders", "theta"} <= set(sif.coords)
        assert sif["KII_hat"].dtype == complex and sif["KII_hat"].attrs["units"] == "Pa m^0.5"
    with _open(out, "energy") as energy, _open(out, "timing") as timing:
        assert not energy.data_vars and "dissipation" in energy.attrs and "total" in timing.attrs


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("xarray_sweep")
    spec = write_spec(folder)
    ok(run_sweep("run", spec, "--jobs", "2", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    ok(run_sweep("merge", spec, folder / "merged.h5"))
    return folder


def test_merged_curves_indexed_by_k2a(sweep):
    merged = sweep / "merged.h5"
    with h5py.File(merged, "r") as f:
        curves = []
        f["curves"].visititems(lambda name, obj: curves.append(name) if "k2a" in getattr(obj, "keys", lambda: ())()
                               else None)
    assert len(curves) == 2 * len(LABELS), curves
    for name in curves:
        with _open(merged, f"curves/{name}") as ds:
            assert dict(ds.sizes) == {"k2a": len(TINY["vary"]["load.k2a"])}, name
            assert list(ds.indexes) == ["k2a"] and list(ds["k2a"].values) == [0.0, 1.0], name
            assert ds["k2a"].attrs["units"] == "1" and ds["KII_over_static_beta0"].attrs["units"] == "1"
            for var in ("KII_over_static_beta0", "KIII_over_static_beta90", "task", "converged"):
                assert ds[var].dims == ("k2a",) and ds[var].attrs["description"], (name, var)
            assert ds["converged"].dtype == bool and np.all(np.isfinite(ds["KII_over_static_beta0"]))
            assert "b_over_a" in ds.attrs


def test_task_files_open_labelled(sweep):
    for path in task_files(sweep):
        for label in LABELS:
            with _open(path, f"{label}/sif") as sif:
                main = "KII" if label == "no_contact" else "KII_hat"
                assert sif[main].dims[-1] == "beta" and "beta_deg" in sif.coords, (path.name, label)
                assert not [d for d in sif.dims if d.startswith("phony_dim")], (path.name, label)
