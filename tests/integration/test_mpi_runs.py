"""The command line under mpirun: rank-count, scalar-type and symmetry independence, the HDF5 contract,
and the one-line error path for bad input (every job with a timeout; see mpi_util.run_mpi)."""
import os
import re

import h5py
import numpy as np
import pytest
import yaml

from mpi_util import REPO_ROOT, has_mpirun, has_scalar, run_mpi, skip_reason

pytestmark = [pytest.mark.mpi, pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")]

# Same dense LU on the same matrix, only the order of floating-point operations changes
# (LAPACK vs ScaLAPACK, complex vs real 2×2 embedding, quarter folding vs full): the brief's 1e-10,
# relative to max |value| (these systems have condition numbers ~1e2–1e3, so ~1e-13 is typical).
AGREE_TOL = 1e-10
# Timeouts [s]: a good run on this small mesh takes ~1.5 s (full symmetry a few s); bad input exits
# before any numerics (brief: 60 s).
RUN_TIMEOUT = 300
BAD_TIMEOUT = 60
# Small mesh and frequency for every run here (the brief's choice).
SMALL = ["--set", "mesh.n_front=96", "--set", "load.k2a=1.5"]
PENNY = str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml")
ERROR_PREFIX = "bie_mpi: error:"


def _run_ok(nranks, out, extra=(), scalar="complex"):
    res = run_mpi(nranks, [PENNY, *SMALL, "--set", f"output.path={out}", *extra], scalar=scalar,
                  timeout=RUN_TIMEOUT, cwd=REPO_ROOT)
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    assert os.path.isfile(out)
    return res


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    return tmp_path_factory.mktemp("mpi_runs")


_runs = {}


def output(outdir, name):
    """Run (once) and return the output path of one of the named configurations."""
    configs = {
        "c1": (1, (), "complex"),
        "c2": (2, (), "complex"),
        "r2": (2, (), "real"),
        "f2": (2, ("--set", "solver.symmetry=full"), "complex"),
    }
    if name not in _runs:
        n, extra, scalar = configs[name]
        out = str(outdir / f"{name}.h5")
        _runs[name] = (out, _run_ok(n, out, extra, scalar))
    return _runs[name][0]


def read(path):
    with h5py.File(path, "r") as f:
        return {
            "attrs": dict(f.attrs),
            "data": {f"{g}/{k}": f[g][k][()] for g in f for k in f[g]},
            "gattrs": {g: dict(f[g].attrs) for g in f},
            "groups": set(f),
        }


def assert_agree(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (what, a.shape, b.shape)
    scale = np.abs(a).max()
    diff = np.abs(a - b).max()
    assert diff <= AGREE_TOL * scale, f"{what}: max diff {diff:.3g} vs max |value| {scale:.3g}"


# --- (a) 1 vs 2 ranks ----------------------------------------------------------------------------

def test_one_vs_two_ranks(outdir):
    a, b = read(output(outdir, "c1")), read(output(outdir, "c2"))
    for key in ("sif/KII", "sif/KIII", "solution/du"):
        assert_agree(a["data"][key], b["data"][key], key)
    assert a["attrs"]["mpi_size"] == 1 and b["attrs"]["mpi_size"] == 2


# --- (b) real vs complex build -------------------------------------------------------------------

def test_real_vs_complex_build(outdir):
    if not has_scalar("real"):
        pytest.skip(skip_reason("real"))
    c, r = read(output(outdir, "c2")), read(output(outdir, "r2"))
    assert r["attrs"]["scalar_type"] == "float64" and c["attrs"]["scalar_type"] == "complex128"
    for key in ("sif/KII", "sif/KIII", "solution/du"):
        assert_agree(c["data"][key], r["data"][key], key)
    assert np.iscomplexobj(r["data"]["solution/du"])


# --- (c) quarter vs full symmetry ----------------------------------------------------------------

def test_quarter_vs_full(outdir):
    q, f = read(output(outdir, "c2")), read(output(outdir, "f2"))
    assert q["gattrs"]["mesh"]["quarter"] and not f["gattrs"]["mesh"]["quarter"]
    nq = q["data"]["solution/du"].shape[0]
    assert f["data"]["solution/du"].shape[0] == 4 * nq
    beta_f = f["data"]["sif/beta_deg"]
    first = (beta_f > 0) & (beta_f < 90)
    assert first.sum() == len(q["data"]["sif/beta_deg"])
    np.testing.assert_allclose(beta_f[first], q["data"]["sif/beta_deg"], atol=1e-9)
    for key in ("sif/KII", "sif/KIII"):
        assert_agree(q["data"][key], f["data"][key][first], key)
    for key in ("sif/KII_over_static", "sif/KIII_over_static"):
        assert_agree(q["data"][key], f["data"][key][first], key)
    assert_agree(q["data"]["solution/du"], f["data"]["solution/du"][:nq], "solution/du (first quadrant)")
    np.testing.assert_allclose(f["data"]["mesh/centroids"][:nq], q["data"]["mesh/centroids"], atol=1e-14)
    # the scalar attributes come from the first quadrant's stations in both runs
    for k in ("KII_max_over_static_beta0", "KIII_max_over_static_beta90"):
        assert abs(q["gattrs"]["sif"][k] - f["gattrs"]["sif"][k]) <= AGREE_TOL * abs(q["gattrs"]["sif"][k])


# --- (d) the HDF5 contract -----------------------------------------------------------------------

def test_hdf5_contract(outdir):
    import bie_mpi
    from bie_mpi import config as casemod

    path = output(outdir, "c2")
    h = read(path)
    at = h["attrs"]
    assert {"bie_mpi_version", "case", "petsc_version", "scalar_type", "mpi_size"} <= set(at)
    assert at["bie_mpi_version"] == bie_mpi.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", at["petsc_version"])
    assert at["scalar_type"] == "complex128"
    assert at["mpi_size"] == 2
    case = casemod.validate(yaml.safe_load(at["case"]))
    assert case["mesh"]["n_front"] == 96 and case["load"]["k2a"] == 1.5
    assert case["output"]["path"] == path
    assert casemod.dump(case) == at["case"]

    assert {"mesh", "solution", "sif", "timing"} <= h["groups"]
    d = h["data"]
    n = d["mesh/areas"].shape[0]
    assert d["mesh/centroids"].shape == (n, 2)
    assert d["mesh/areas"].shape == (n,)
    assert d["solution/du"].shape == (n, 2) and np.iscomplexobj(d["solution/du"])
    # quarter mesh of the unit penny: areas in m² sum to ~π/4
    assert d["mesh/areas"].sum() == pytest.approx(np.pi / 4, rel=5e-3)

    m = d["sif/beta_deg"].shape[0]
    assert m > 0
    for key in ("beta_deg", "KII", "KIII", "KII_static", "KIII_static", "KII_over_static", "KIII_over_static"):
        assert d[f"sif/{key}"].shape == (m,), key
    assert np.iscomplexobj(d["sif/KII"]) and np.iscomplexobj(d["sif/KIII"])
    assert np.all(np.diff(d["sif/beta_deg"]) > 0)
    for mode in ("KII", "KIII"):
        st = d[f"sif/{mode}_static"]
        r = d[f"sif/{mode}_over_static"]
        zero = np.abs(st) <= 1e-9 * np.abs(st).max()
        np.testing.assert_array_equal(np.isnan(r), zero)
        np.testing.assert_allclose(r[~zero], np.abs(d[f"sif/{mode}"][~zero]) / np.abs(st[~zero]), rtol=1e-12)
    sa = h["gattrs"]["sif"]
    for k in ("KII_max_over_static_beta0", "KIII_max_over_static_beta90"):
        assert k in sa and np.isfinite(sa[k]) and 1.0 < sa[k] < 2.0   # k2a = 1.5 is near the peak
    t = h["gattrs"]["timing"]
    for k in ("assembly", "factorisation", "solve", "total"):
        assert k in t and t[k] >= 0
    assert t["total"] >= t["assembly"] + t["factorisation"] + t["solve"]

    assert not [p for p in os.listdir(os.path.dirname(path)) if ".tmp-" in p]


def test_full_symmetry_nan_where_static_zero(outdir):
    """Over the whole front the NaN rule must still hold (and the stations cover 0..360°)."""
    h = read(output(outdir, "f2"))
    d = h["data"]
    b = d["sif/beta_deg"]
    assert b.min() >= 0 and b.max() < 360
    for mode in ("KII", "KIII"):
        st = d[f"sif/{mode}_static"]
        zero = np.abs(st) <= 1e-9 * np.abs(st).max()
        np.testing.assert_array_equal(np.isnan(d[f"sif/{mode}_over_static"]), zero)
    assert not [p for p in os.listdir(outdir) if ".tmp-" in p]


# --- (e) bad input -------------------------------------------------------------------------------

def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


GOOD_CASE = ("material: {E: 200.0e9, nu: 0.25, rho: 7800.0}\ncrack: {a: 1.0, b: 1.0}\n"
             "load: {k2a: 1.0}\nmesh: {n_front: 64}\n")


def _bad_inputs(tmp_path):
    """name -> (argv, text that must appear in the error line)."""
    return {
        "missing file": ([str(tmp_path / "nope.yaml")], "nope.yaml"),
        "malformed yaml": ([_write(tmp_path, "bad.yaml", "material: {E: 1.0, nu: 0.25\ncrack: [\n")],
                           "malformed YAML"),
        "missing material.E": ([_write(tmp_path, "noE.yaml", GOOD_CASE.replace("E: 200.0e9, ", ""))],
                               "material.E"),
        "mistyped key": ([_write(tmp_path, "ok.yaml", GOOD_CASE), "--set", "mesh.nfront=64"], "mesh.nfront"),
        "wrong type": ([_write(tmp_path, "big.yaml", GOOD_CASE.replace("a: 1.0", 'a: "big"'))], "crack.a"),
        "b > a": ([_write(tmp_path, "ok.yaml", GOOD_CASE), "--set", "crack.b=2.0"], "crack.b"),
        "nu = 0.7": ([_write(tmp_path, "ok.yaml", GOOD_CASE), "--set", "material.nu=0.7"], "material.nu"),
        "negative k2a": ([_write(tmp_path, "ok.yaml", GOOD_CASE), "--set", "load.k2a=-1"], "load.k2a"),
        "band too deep": ([_write(tmp_path, "ok.yaml", GOOD_CASE), "--set", "mesh.band_rings=8"],
                          "mesh.band_rings"),
    }


BAD_NAMES = ["missing file", "malformed yaml", "missing material.E", "mistyped key", "wrong type",
             "b > a", "nu = 0.7", "negative k2a", "band too deep"]


def _assert_one_error_line(res, fragment):
    assert res.returncode == 2, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith(ERROR_PREFIX)]
    assert len(lines) == 1, res.stderr
    assert fragment in lines[0], lines[0]
    assert "Traceback" not in res.stderr
    return lines[0]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_input(tmp_path, name):
    argv, fragment = _bad_inputs(tmp_path)[name]
    out = tmp_path / "out" / "result.h5"
    res = run_mpi(2, [*argv, "--set", f"output.path={out}"], timeout=BAD_TIMEOUT, cwd=tmp_path)
    line = _assert_one_error_line(res, fragment)
    if name == "mistyped key":
        assert "did you mean n_front" in line
    assert not out.exists()
    assert not list(tmp_path.rglob("*.h5")) and not list(tmp_path.rglob("*.tmp-*"))


def test_existing_output_without_overwrite(tmp_path):
    case = _write(tmp_path, "ok.yaml", GOOD_CASE)
    out = tmp_path / "result.h5"
    out.write_bytes(b"not really hdf5, and must stay so")
    os.utime(out, (1_000_000_000, 1_000_000_000))
    res = run_mpi(2, [case, "--set", f"output.path={out}"], timeout=BAD_TIMEOUT, cwd=tmp_path)
    _assert_one_error_line(res, "output.path")
    assert "--overwrite" in res.stderr
    assert out.read_bytes() == b"not really hdf5, and must stay so"
    assert os.stat(out).st_mtime == 1_000_000_000
    assert not list(tmp_path.rglob("*.tmp-*"))
