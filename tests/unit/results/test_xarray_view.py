"""results.xarray_view.to_dataset (Result.to_xarray): the variables, dimensions, coordinates, units
(the file's table, results.layout) and attrs of a solved case, the whole front on beta_front, the same
Dataset from a Result and from its file; and xarray imported only when asked for."""
import subprocess

import numpy as np
import pytest

from mpi_util import mpi_env, python_executable
from small_results import case, groups

from bie_mpi.results import layout
from bie_mpi.results.result import Result

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")


@pytest.fixture(scope="module", params=("free", "contact"))
def result(request):
    return Result(case(request.param), groups(request.param))


def test_variables_dims_and_units(result):
    ds = result.to_xarray()
    contact = result.contact
    want = {"KII_over_static": ("beta",), "KIII_over_static": ("beta",), "KII_static": ("beta",),
            "KIII_static": ("beta",), "areas": ("element",)}
    if contact:
        want.update(KII_hat=("order", "beta"), KIII_hat=("order", "beta"), KII_t=("time", "beta"),
                    KIII_t=("time", "beta"), du_hat=("order", "element", "component"), history=("iteration",),
                    **{k: ("time", "element", "component") for k in ("slip", "traction", "slip_over_static_centre")})
    else:
        want.update(KII=("beta",), KIII=("beta",), du=("element", "component"))
    for name, dims in want.items():
        e = layout.entry(name, result.groups.get("time", ({}, {}))[1])
        assert ds[name].dims == dims, name
        assert ds[name].attrs == {"units": e.units, "description": e.description}, name
    assert np.iscomplexobj(ds["KII_hat" if contact else "KII"].values)
    np.testing.assert_array_equal(ds["KII_hat" if contact else "KII"].values, result.KII)
    np.testing.assert_array_equal(ds["du_hat" if contact else "du"].values, result.du)


def test_coordinates(result):
    ds = result.to_xarray()
    np.testing.assert_array_equal(ds["beta_deg"].values, result.beta_deg)
    assert ds["beta_deg"].dims == ("beta",) and ds["beta_deg"].attrs["units"] == "deg"
    np.testing.assert_array_equal(ds["x1"].values, result.centroids[:, 0])
    np.testing.assert_array_equal(ds["x2"].values, result.centroids[:, 1])
    assert ds["x1"].dims == ("element",) and ds["x1"].attrs["units"] == "m"
    assert list(ds["component"].values) == ["x1", "x2"]
    if result.contact:
        np.testing.assert_array_equal(ds["orders"].values, result.groups["solution"][0]["orders"])
        np.testing.assert_array_equal(ds["theta"].values, result.time["theta"])
        np.testing.assert_array_equal(ds["t"].values, result.time["t"])
        assert ds["t"].dims == ds["theta"].dims == ("time",) and ds["t"].attrs["units"] == "s"


def test_whole_front(result):
    ds = result.to_xarray()
    front = result.front()
    m = len(result.beta_deg)
    assert ds.sizes["beta_front"] == 4 * m                 # quarter symmetry: four quadrants
    np.testing.assert_array_equal(ds["beta_front_deg"].values, front["beta_deg"])
    for name in ("KII", "KIII", "KII_over_static", "KIII_over_static"):
        np.testing.assert_array_equal(ds[f"{name}_front"].values, front[name])
        assert ds[f"{name}_front"].dims[-1] == "beta_front"
    assert ds["KII_front"].dims == (("order", "beta_front") if result.contact else ("beta_front",))
    assert ds["KII_front"].attrs["units"] == "Pa m^0.5" and ds["KII_over_static_front"].attrs["units"] == "1"


def test_attrs(result):
    ds = result.to_xarray()
    a = result.groups["sif"][1]
    assert ds.attrs["KII_max_over_static_beta0"] == a["KII_max_over_static_beta0"]
    assert ds.attrs["KIII_max_over_static_beta90"] == a["KIII_max_over_static_beta90"]
    import yaml
    assert yaml.safe_load(ds.attrs["case"]) == result.case
    assert ds.attrs["k2a"] == result.k2a
    if result.contact:
        assert ds.attrs["convergence_converged"] == 1 and "energy_dissipation" in ds.attrs


def test_same_dataset_from_the_file(result, tmp_path):
    back = Result.from_file(result.write(str(tmp_path / "r.h5")))
    mine, theirs = result.to_xarray(), back.to_xarray()
    theirs.attrs.pop("case"), mine.attrs.pop("case")
    xr.testing.assert_identical(mine, theirs)


def test_xarray_is_imported_only_when_asked():
    """The solver, the writer and the Result do not need xarray."""
    code = ("import sys, bie_mpi, bie_mpi.results.result, bie_mpi.results.writer, bie_mpi.app.drivers, "
            "bie_mpi.app.sweep.merge; assert 'xarray' not in sys.modules and 'h5netcdf' not in sys.modules")
    res = subprocess.run([python_executable(), "-c", code], env=mpi_env("complex"), capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
