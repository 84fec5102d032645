"""postprocess/fig2_contact_maps.py (the seed's Fig. 2) on a small contact run: the files, the printed
stick fractions, the Jenkins stick phase after the load reversal, and the one-line refusals."""
import re
import shutil

import h5py
import pytest
import yaml

from mpi_util import REPO_ROOT, has_scalar, mpi_env, python_executable, run_command, skip_reason

pytestmark = pytest.mark.skipif(not has_scalar("complex"), reason=skip_reason("complex"))

SCRIPT = REPO_ROOT / "postprocess" / "fig2_contact_maps.py"
CASE = REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml"
# The shipped case on the default family: one cell per collocation point (Voronoi, clipped to the crack).
DEFAULT = REPO_ROOT / "cases" / "penny_friction.yaml"
PENNY = REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"
# A solver run on these small meshes takes ~2 s, the figure ~2 s.
RUN_TIMEOUT = 300
FIG_TIMEOUT = 120
# A PNG/PDF of twelve filled panels is ~100 kB or more; an empty or failed figure is a few kB.
MIN_BYTES = 10_000
SMALL_CONTACT = ["--set", "mesh.n_front=64", "--set", "contact.harmonics=4"]
SMALL_DEFAULT = ["--set", "mesh.n_front=32", "--set", "contact.harmonics=4"]
LINE = re.compile(r"wt =\s*([-\d.]+) deg: stick fraction ([-\d.eE+naif]+)")


def _solve(case, out, extra=()):
    res = run_command([python_executable(), "-m", "bie_mpi", case, *extra, "--set", f"output.path={out}"],
                      env=mpi_env("complex"), timeout=RUN_TIMEOUT, cwd=REPO_ROOT)
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    return out


def _figure(h5, *args):
    return run_command([python_executable(), SCRIPT, h5, *args], env=mpi_env("complex"), timeout=FIG_TIMEOUT,
                       cwd=REPO_ROOT)


@pytest.fixture(scope="module", params=["constant", "sqrt_quadratic"])
def contact_h5(request, tmp_path_factory):
    case, small = (CASE, SMALL_CONTACT) if request.param == "constant" else (DEFAULT, SMALL_DEFAULT)
    return _solve(case, tmp_path_factory.mktemp("fig2") / "p.h5", small)


@pytest.fixture(scope="module")
def figure(contact_h5, tmp_path_factory):
    prefix = tmp_path_factory.mktemp("fig2_out") / "fig2"
    res = _figure(contact_h5, "--out", prefix, "--instants", "6")
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    fractions = {round(float(p), 6): float(f) for p, f in LINE.findall(res.stdout)}
    return prefix, fractions, res


def _stick(fractions, phase_deg):
    return fractions[min(fractions, key=lambda p: abs(p - phase_deg))]


def test_files_written(figure):
    prefix, _, _ = figure
    for ext in ("png", "pdf"):
        path = prefix.parent / f"{prefix.name}.{ext}"
        assert path.is_file(), f"{path} not written"
        assert path.stat().st_size > MIN_BYTES, f"{path}: {path.stat().st_size} bytes, a trivial figure"


def test_stick_fractions_printed_in_unit_interval(figure):
    _, fractions, res = figure
    assert len(fractions) == 6, f"expected 6 instants, got:\n{res.stdout}"
    phases = sorted(fractions)
    assert phases[0] == 0.0 and phases[-1] < 180.0          # half a period from ωt = 0
    for phase, frac in fractions.items():
        assert 0.0 <= frac <= 1.0, f"ωt = {phase}°: stick fraction {frac} outside [0, 1]"


def test_jenkins_sticks_after_load_reversal(figure):
    """p* = τ cos ωt: the load peaks and reverses (its rate changes sign) at ωt = 0. The faces slip
    up to the peak (here a little past it: radiation and inertia), then, with g/τ = 0.3, the whole
    crack sticks until the traction change 2g has built up (ωt ≈ arccos(1 − 2g/τ) ≈ 66° quasi-statically),
    then slips the other way through ωt = 90°, where p* changes sign at its largest rate.
    On the 16-sample grid of this run the instants drawn are 0, 22.5, 67.5, 90, 112.5, 157.5°."""
    _, fractions, res = figure
    at_peak, after_reversal, at_sign_change = (_stick(fractions, p) for p in (0.0, 22.5, 90.0))
    assert at_peak < after_reversal, f"no stick phase after the load reversal:\n{res.stdout}"
    assert at_sign_change < after_reversal, f"sticks more where p* changes sign than after the reversal:\n{res.stdout}"
    assert after_reversal > 0.99, f"g/τ = 0.3: the whole crack should stick just after the reversal:\n{res.stdout}"


def test_refuses_no_contact_file(tmp_path):
    h5 = _solve(PENNY, tmp_path / "free.h5", ["--set", "mesh.n_front=64"])
    res = _figure(h5, "--out", tmp_path / "x")
    assert res.returncode != 0
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a contact run" in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "x.png").exists()


def test_refuses_mesh_mismatch(contact_h5, tmp_path):
    """A file whose stored case does not rebuild the stored mesh (here: n_front edited) is refused."""
    h5 = tmp_path / "edited.h5"
    shutil.copy(contact_h5, h5)
    with h5py.File(h5, "r+") as f:
        case = yaml.safe_load(f.attrs["case"])
        case["mesh"]["n_front"] = 96
        f.attrs["case"] = yaml.safe_dump(case, sort_keys=False)
    res = _figure(h5, "--out", tmp_path / "x")
    assert res.returncode != 0
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "does not match /mesh/centroids" in lines[0], res.stderr


def test_refuses_missing_file(tmp_path):
    res = _figure(tmp_path / "nothing.h5")
    assert res.returncode != 0
    assert len(res.stderr.strip().splitlines()) == 1 and "no such file" in res.stderr
