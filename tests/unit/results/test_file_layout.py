"""The self-describing output file (results.layout applied by results.writer.write): every dataset has
its units and description, every group of a solved case opens in xarray (engine h5netcdf, no phony
dimensions) with the named dimensions and coordinates of the layout, values unchanged (complex stays
complex); a file read back (Result.from_file) and written again keeps that layout; datasets outside
the layout are stored as given."""
import h5py
import numpy as np
import pytest

from small_results import case, groups

from bie_mpi import config
from bie_mpi.results import layout, writer
from bie_mpi.results.result import Result

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

KINDS = ("free", "weighted", "contact", "quasi_static")
# The groups holding datasets, and those made of attributes only.
DATA_GROUPS = {"free": ("mesh", "solution", "sif"), "weighted": ("mesh", "solution", "sif"),
               "contact": ("mesh", "solution", "time", "sif", "convergence"),
               "quasi_static": ("mesh", "solution", "time", "sif", "convergence")}
ATTR_GROUPS = {"free": ("timing",), "weighted": ("timing",), "contact": ("timing", "energy"),
               "quasi_static": ("timing", "energy")}
# Coordinates each group must open with (name -> its dimension).
COORDS = {"mesh": {"component": "component"}, "solution": {"component": "component"},
          "sif": {"beta_deg": "beta"}, "time": {"component": "component", "t": "time", "theta": "time"},
          "convergence": {}}
CONTACT_COORDS = {"solution": {"orders": "order"}, "sif": {"orders": "order", "theta": "time"}}


@pytest.fixture(scope="module", params=KINDS)
def written(request, tmp_path_factory):
    kind = request.param
    path = tmp_path_factory.mktemp(kind) / f"{kind}.h5"
    writer.write(str(path), {"case": config.dump(case(kind))}, groups(kind))
    return kind, path


def _open(path, group):
    return xr.open_dataset(path, group=group, engine="h5netcdf")


def test_layout_covers_every_dataset_of_a_solve():
    """One table for the whole layout: nothing the library writes is left out of it."""
    for kind in KINDS:
        for name, (data, _) in groups(kind).items():
            missing = sorted(set(data) - set(layout.DATASETS))
            assert not missing, (kind, name, missing)
    for name, e in layout.DATASETS.items():
        assert e.units and e.description and "\n" not in e.description, name
        assert all(d in layout.DIMS for d in e.dims), name


def test_every_dataset_has_units_and_description(written):
    kind, path = written
    seen = []
    with h5py.File(path, "r") as f:
        def check(name, obj):
            if isinstance(obj, h5py.Dataset):
                seen.append(name)
                assert obj.attrs["units"] and obj.attrs["description"], name
        f.visititems(check)
        for group in DATA_GROUPS[kind]:
            for name in groups(kind)[group][0]:
                e = layout.entry(name, groups(kind)[group][1])
                assert f[group][name].attrs["units"] == e.units, (group, name)
                assert f[group][name].attrs["description"] == e.description, (group, name)
    assert seen


def test_groups_open_in_xarray_with_named_dims(written):
    """Every data variable of every group: the layout's dims, units and description, the file's values."""
    kind, path = written
    for group in DATA_GROUPS[kind]:
        data, gattrs = groups(kind)[group]
        with _open(path, group) as ds:
            assert not [d for d in ds.dims if d.startswith("phony_dim")], (group, dict(ds.dims))
            for name, values in data.items():
                e = layout.entry(name, gattrs)
                var = ds[name]
                assert var.dims == e.dims, (group, name, var.dims)
                assert var.attrs["units"] == e.units and var.attrs["description"] == e.description, (group, name)
                assert var.dtype == np.asarray(values).dtype, (group, name)
                np.testing.assert_array_equal(var.values, values)
            want = dict(COORDS[group], **(CONTACT_COORDS.get(group, {}) if "convergence" in DATA_GROUPS[kind] else {}))
            for name, dim in want.items():
                assert name in ds.coords and ds.coords[name].dims == (dim,), (group, name, list(ds.coords))


def test_complex_and_coordinates(written):
    kind, path = written
    with _open(path, "sif") as sif, _open(path, "mesh") as mesh:
        assert sif["beta_deg"].attrs["units"] == "deg"
        assert list(mesh["component"].values) == ["x1", "x2"]
        main = "KII_hat" if kind in ("contact", "quasi_static") else "KII"
        assert np.iscomplexobj(sif[main].values) and sif[main].attrs["units"] == "Pa m^0.5"
        assert sif["KII_over_static"].attrs["units"] == "1"
        assert sif.attrs["KII_max_over_static_beta0"] == groups(kind)["sif"][1]["KII_max_over_static_beta0"]
        if main == "KII_hat":
            assert sif["KII_hat"].dims == ("order", "beta") and sif["KII_t"].dims == ("time", "beta")
            np.testing.assert_array_equal(sif["orders"].values, [1, 3, 5, 7])


def test_time_units(written):
    """t in s; with k2a = 0 (quasi-static) it is the load phase, in rad (the time group's unit_t)."""
    kind, path = written
    if "time" not in DATA_GROUPS[kind]:
        return
    with _open(path, "time") as ds:
        assert ds["t"].dtype == float and ds["theta"].attrs["units"] == "rad"
        assert ds["t"].attrs["units"] == ("rad" if kind == "quasi_static" else "s")
        assert ds["traction"].dims == ("time", "element", "component") and ds["traction"].attrs["units"] == "Pa"


def test_attribute_groups_stay_attributes(written):
    kind, path = written
    for group in ATTR_GROUPS[kind]:
        with _open(path, group) as ds:
            assert not ds.data_vars and not ds.dims
            assert dict(ds.attrs) == pytest.approx(groups(kind)[group][1])


def test_read_back_and_written_again_keeps_the_layout(written, tmp_path):
    """Result.from_file sees the dimension scales as datasets; Result.write makes them again, once."""
    kind, path = written
    again = Result.from_file(str(path)).write(str(tmp_path / "again.h5"))
    with h5py.File(path, "r") as a, h5py.File(again, "r") as b:
        for group in DATA_GROUPS[kind]:
            assert set(a[group]) == set(b[group]), group
            for name in a[group]:
                assert a[group][name].dims[0].keys() == b[group][name].dims[0].keys() or not a[group][name].shape
                np.testing.assert_array_equal(a[group][name][()], b[group][name][()])
    with _open(path, "sif") as x, _open(again, "sif") as y:
        xr.testing.assert_identical(x, y)


def test_names_outside_the_layout_are_stored_as_given(tmp_path):
    """An unknown dataset, and a known name whose shape does not fit its dims, are written without
    dimension scales (phony dims in xarray), the known one with its units all the same."""
    path = tmp_path / "x.h5"
    writer.write(str(path), {}, {"g": ({"other": np.ones((2, 3)), "KII": np.ones((2, 3))}, {"a": 1})})
    with h5py.File(path, "r") as f:
        assert set(f["g"]) == {"other", "KII"}
        assert "units" not in f["g/other"].attrs and f["g/KII"].attrs["units"] == "Pa m^0.5"
        assert not any(len(d) for d in f["g/KII"].dims)
    with xr.open_dataset(path, group="g", engine="h5netcdf", phony_dims="sort") as ds:
        assert all(d.startswith("phony_dim") for d in ds.dims)
