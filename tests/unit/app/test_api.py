"""The Python API (bie_mpi.app.api): solve, overrides, Result fields, whole-front SIFs, files, logging,
and the README's example run as written (with its output in a temporary folder)."""
import logging
import re
import subprocess

import numpy as np
import pytest

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
from bie_mpi.config import CaseError
from mpi_util import REPO_ROOT, mpi_env, python_executable

PENNY = REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"
FRICTION = REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml"
SMALL = {"mesh.n_front": 64}
# The same arithmetic through the API and through the file: only rounding of the HDF5 round trip (none).
SAME = 1e-14


@pytest.fixture(scope="module")
def free():
    from mpi4py import MPI
    return bie_mpi.solve(PENNY, overrides=SMALL, comm=MPI.COMM_SELF)


@pytest.fixture(scope="module")
def contact():
    from mpi4py import MPI
    return bie_mpi.solve(FRICTION, overrides={"mesh.n_front": 64, "contact.harmonics": 4}, comm=MPI.COMM_SELF)


def test_solve_matches_the_driver(free):
    from mpi4py import MPI
    from bie_mpi.app.api import resolve
    from bie_mpi.app.drivers import solve_case
    groups = solve_case(resolve(PENNY, SMALL), MPI.COMM_SELF)
    a = groups["sif"][1]
    assert free.peak_ratios == (a["KII_max_over_static_beta0"], a["KIII_max_over_static_beta90"])
    np.testing.assert_array_equal(free.KII, groups["sif"][0]["KII"])


def test_overrides_as_mapping_or_list_and_bad_input():
    from bie_mpi.app.api import resolve
    as_dict = resolve(PENNY, {"load.k2a": 2.5, "mesh.n_front": 128})
    as_list = resolve(PENNY, ["load.k2a=2.5", "mesh.n_front=128"])
    assert as_dict == as_list and as_dict["load"]["k2a"] == 2.5 and as_dict["mesh"]["n_front"] == 128
    raw = {"material": {"E": 200e9, "nu": 0.25, "rho": 7800.0}, "crack": {"a": 1.0, "b": 0.5}, "load": {"k2a": 1.0}}
    assert resolve(raw, {"mesh.n_front": 176})["crack"]["b"] == 0.5
    assert resolve(resolve(raw), None) == resolve(raw)          # a resolved case resolves to itself
    with pytest.raises(CaseError, match="mesh.n_front"):
        resolve(PENNY, {"mesh.n_front": 7})


def test_result_fields(free, contact):
    assert not free.contact and free.du.shape == (len(free.centroids), 2)
    assert free.KII.shape == free.beta_deg.shape and np.iscomplexobj(free.KII)
    assert contact.contact and contact.KII.shape == (4, len(contact.beta_deg))
    t = contact.time
    assert t["slip"].shape == (16, len(contact.centroids), 2) and t["KII_t"].shape == (16, len(contact.beta_deg))
    assert contact.convergence["converged"] and contact.convergence["iterations"] > 0
    assert free.convergence is None and free.timing["total"] > 0
    assert "a/b = 1" in repr(free) and "no contact" in repr(free) and "k_tau = 0.3" in repr(contact)


def test_front_unfolds_the_quarter_by_symmetry(free):
    """K_II even about β = 0 and odd about 90°, K_III the reverse; the ratios even about both."""
    q = free.front()
    b = q["beta_deg"]
    n = len(free.beta_deg)
    assert len(b) == 4 * n and np.all(np.diff(b) > 0) and 0 < b[0] and b[-1] < 360
    for deg, ii, iii in ((lambda x: -x, 1, -1), (lambda x: 180 - x, -1, 1), (lambda x: 180 + x, -1, -1)):
        for j, beta in enumerate(free.beta_deg):
            k = int(np.argmin(np.abs(b - np.mod(deg(beta), 360))))
            assert abs(b[k] - np.mod(deg(beta), 360)) < 1e-9
            assert q["KII"][k] == pytest.approx(ii * free.KII[j], rel=SAME)
            assert q["KIII"][k] == pytest.approx(iii * free.KIII[j], rel=SAME)
            assert q["KII_over_static"][k] == pytest.approx(free.KII_over_static[j], rel=SAME)


def test_write_and_load_round_trip(contact, tmp_path):
    path = contact.write(tmp_path / "c.h5")
    back = bie_mpi.load(path)
    assert back.case == contact.case and back.peak_ratios == contact.peak_ratios
    np.testing.assert_array_equal(back.time["traction"], contact.time["traction"])
    np.testing.assert_array_equal(back.KIII, contact.KIII)


def test_quiet_by_default_and_redirectable(caplog, capsys):
    from mpi4py import MPI
    with caplog.at_level(logging.INFO, logger="bie_mpi"):
        bie_mpi.solve(PENNY, overrides=SMALL, comm=MPI.COMM_SELF)
    out = capsys.readouterr()
    assert out.out == "" and out.err == "", "the library prints nothing itself without verbose"
    assert any("K_II/K_st" in r.getMessage() for r in caplog.records), "progress goes to the bie_mpi logger"


def test_verbose_prints_the_cli_lines(capsys):
    from mpi4py import MPI
    bie_mpi.solve(PENNY, overrides=SMALL, comm=MPI.COMM_SELF, verbose=True)
    out = capsys.readouterr().out
    assert re.search(r"^bie_mpi: assembled \d+x\d+ in", out, re.M) and "bie_mpi: K_II/K_st" in out
    assert not logging.getLogger("bie_mpi").handlers, "verbose removes its handlers afterwards"


def test_readme_example_runs(tmp_path):
    """The README's Python API block, as written, with its output file under tmp_path."""
    text = (REPO_ROOT / "README.md").read_text()
    block = re.search(r"## Python API\n\n```python\n(.*?)```", text, re.S).group(1)
    block = block.replace('"results/', f'"{tmp_path}/')
    res = subprocess.run([python_executable(), "-c", block], cwd=str(REPO_ROOT), env=mpi_env("complex"),
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "Result(a/b = 1, k2a = 2, no contact" in res.stdout
    assert "bie_mpi: friction loop:" in res.stdout            # verbose=True on the second call
    assert (tmp_path / "penny_k2.h5").exists()
