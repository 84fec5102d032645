"""The default family (mesh.element = sqrt_quadratic) through the command line under MPI: the shipped
no-contact cases against the independent values at two k2a, and with friction (cases/penny_friction.yaml
switched to the family) the same answer on 1, 2 and 3 ranks, real and complex builds, quarter and full crack."""
import h5py
import numpy as np
import pytest

from mpi_util import REPO_ROOT, has_scalar, run_mpi

PENNY = str(REPO_ROOT / "cases" / "penny.yaml")
ELLIPSE = str(REPO_ROOT / "cases" / "ellipse_a2.yaml")
FRICTION = str(REPO_ROOT / "cases" / "penny_friction.yaml")
# ../shared/reference/README.md (independent spectral Galerkin values): (K_II at β = 0, K_III at β = 90°).
# n_front auto: 40 (penny, 2), 72 (penny, 5), 48 (a/b = 2, 3).
REFERENCE = {(PENNY, 2.0): (1.23556, 1.17948), (PENNY, 5.0): (0.48147, 0.91758), (ELLIPSE, 3.0): (1.16863, 1.29633)}
# The bound for the default setting; measured −0.002 / −0.003 % (penny, 2), −0.019 / +0.006 %
# (penny, 5) and ≤ 0.002 % (a/b = 2, 3).
REF_TOL = 1e-3
# Friction, n_front 40 with 4 harmonics at k2a = 1.5 (harmonics 1 and 3 assembled, 5 and 7 closed):
# rank counts, builds and symmetries differ by LU rounding and the loop's stop at 1e-11.
AGREE_TOL = 1e-8
# The full crack's loop takes another path to the same 1e-11 stop (4× the unknowns, its own Anderson
# history): measured 3.6e-8 in K/K_st against the quarter run.
QUARTER_FULL_TOL = 1e-7
SMALL = ["--set", "mesh.element=sqrt_quadratic", "--set", "mesh.band_rings=auto", "--set", "mesh.front_grading=auto",
         "--set", "solver.sif_rows=auto", "--set", "mesh.n_front=40", "--set", "contact.harmonics=4", "--set", "load.k2a=1.5",
         "--set", "contact.tol=1e-11", "--set", "contact.report_every=1000"]
TIMEOUT = 300
pytestmark = pytest.mark.mpi


def _run(tmp_path, n, name, case, extra=(), scalar="complex"):
    out = tmp_path / f"{name}.h5"
    res = run_mpi(n, [case, *extra, "--set", f"output.path={out}"], scalar=scalar, timeout=TIMEOUT)
    assert res.returncode == 0, res.stderr[-2000:]
    with h5py.File(out, "r") as f:
        data = {k: f[k][()] for k in ("sif/KII_over_static", "sif/KIII_over_static")}
        data.update({k: f[k][()] for k in ("time/slip", "time/traction") if k in f})
        attrs = dict(f["sif"].attrs)
        data["element"] = f["mesh"].attrs["element"]
    return data, attrs


@pytest.mark.parametrize("case, k2a", sorted(REFERENCE))
def test_default_no_contact_against_reference(tmp_path, case, k2a):
    data, attrs = _run(tmp_path, 2, "free", case, ["--set", f"load.k2a={k2a}"])
    assert data["element"] == "sqrt_quadratic"
    assert attrs["method"] == "phi_at_front" and attrs["rows"] == 0
    got = (attrs["KII_max_over_static_beta0"], attrs["KIII_max_over_static_beta90"])
    for g, want in zip(got, REFERENCE[(case, k2a)]):
        assert abs(g / want - 1) < REF_TOL


@pytest.fixture(scope="module")
def friction_runs(tmp_path_factory):
    """The friction case on SMALL, each (ranks, extra --set, build) run once in this module: the 2-rank
    quarter run serves both the rank comparison and the quarter/full comparison (one mpirun, not two)."""
    tmp = tmp_path_factory.mktemp("default_family")
    done = {}

    def get(n, extra=(), scalar="complex"):
        key = (n, tuple(extra), scalar)
        if key not in done:
            done[key] = _run(tmp, n, f"run{len(done)}", FRICTION, [*SMALL, *extra], scalar=scalar)
        return done[key]
    return get


@pytest.fixture(scope="module")
def reference(friction_runs):
    return friction_runs(1)[0]


def _agree(a, b):
    for key in ("sif/KII_over_static", "sif/KIII_over_static", "time/slip", "time/traction"):
        scale = np.nanmax(np.abs(a[key]))
        assert np.nanmax(np.abs(a[key] - b[key])) <= AGREE_TOL * scale, key


@pytest.mark.parametrize("n", [2, 3])
def test_friction_ranks_agree(reference, friction_runs, n):
    _agree(reference, friction_runs(n)[0])


def test_friction_real_build_agrees(reference, friction_runs):
    if not has_scalar("real"):
        pytest.skip("no real PETSc build on this machine")
    _agree(reference, friction_runs(2, scalar="real")[0])


def test_friction_quarter_equals_full(friction_runs):
    """The full crack's SIFs at the quadrant's stations equal the quarter run's (the symmetry survives
    the projection): compare |K|/K_st at β = 0 and 90°."""
    q = friction_runs(2)[1]
    f = friction_runs(2, ["--set", "solver.symmetry=full"])[1]
    for key in ("KII_max_over_static_beta0", "KIII_max_over_static_beta90"):
        assert abs(q[key] - f[key]) <= QUARTER_FULL_TOL * abs(q[key])
