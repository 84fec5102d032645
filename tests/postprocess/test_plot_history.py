"""postprocess/plot_history.py on a small real contact run (solved in this process): the figure, the
numbers it draws (--csv) against /sif/K*_t, /time/slip, /time/traction and the friction bound g·τ,
stations and elements taken from the mirror images of a quarter run (equal to a whole-crack run of
the same case), and the one-line refusal of a no-contact file."""
import h5py
import numpy as np
import pytest
import yaml

from plot_inputs import WHOLE, contact_run, floats, no_contact_run, ok, png_ok, read_csv, refused, run_script

SCRIPT = "plot_history.py"
# Quarter and whole-crack runs of one case agree to round-off (measured 4e-13 of each series' max here).
QUARTER_WHOLE_TOL = 1e-9
# Signs of (K_II, K_III) at the images β, 180° − β, 180° + β, 360° − β of a quadrant station
# (K_II even about β = 0 and odd about 90°, K_III the reverse).
IMAGES = [(lambda b: b, (1, 1)), (lambda b: 180 - b, (-1, 1)), (lambda b: 180 + b, (-1, -1)),
          (lambda b: 360 - b, (1, -1))]
# Signs of (Δu1, Δu2), (q1, q2) at (s1·x1, s2·x2): component 1 even in both, component 2 odd in both.
POINTS = [((0.5, 0.3), (1, 1)), ((-0.5, 0.3), (1, -1)), ((-0.5, -0.3), (1, 1)), ((0.5, -0.3), (1, -1))]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("history_runs")
    return {"quarter": contact_run(d / "quarter.h5"), "whole": contact_run(d / "whole.h5", solver=WHOLE),
            "free": no_contact_run(d / "free.h5")}


def _history(run, tmp_path, beta, at):
    table = tmp_path / f"{run.stem}_{beta}_{at[0]}_{at[1]}.csv"
    res = ok(run_script(SCRIPT, run, "--beta", beta, f"--at={at[0]},{at[1]}", "--out", tmp_path / run.stem,
                        "--formats", "png", "--csv", table))
    png_ok(tmp_path / f"{run.stem}.png")
    return {k: floats(v) for k, v in read_csv(table).items()}, res.stdout


def _stored(run):
    with h5py.File(run, "r") as f:
        out = {k: f[k][()] for k in ("sif/beta_deg", "sif/KII_t", "sif/KIII_t", "time/theta", "time/slip",
                                     "time/traction", "mesh/centroids")}
        out["g_tau"] = f["solution"].attrs["g_over_tau"] * yaml.safe_load(f.attrs["case"])["load"]["tau"]
    return out


@pytest.mark.parametrize("case", range(4))
def test_quarter_series_are_the_stored_ones(runs, tmp_path, case):
    """Image `case` of the station nearest 30° and of the element nearest (0.5, 0.3) m."""
    (image, (k_ii, k_iii)), (at, signs) = IMAGES[case], POINTS[case]
    s = _stored(runs["quarter"])
    j = int(np.argmin(np.abs(s["sif/beta_deg"] - 30.0)))
    beta = image(s["sif/beta_deg"][j])
    x = np.abs(at)
    e = int(np.argmin(np.hypot(*(s["mesh/centroids"] - x).T)))   # the element nearest |at|, and its image
    t, out = _history(runs["quarter"], tmp_path, f"{beta:.6f}", at)
    np.testing.assert_array_equal(t["theta_deg"], np.degrees(s["time/theta"]))
    np.testing.assert_array_equal(t["KII"], k_ii * s["sif/KII_t"][:, j])
    np.testing.assert_array_equal(t["KIII"], k_iii * s["sif/KIII_t"][:, j])
    for c in range(2):
        np.testing.assert_array_equal(t[f"slip{c + 1}"], signs[c] * s["time/slip"][:, e, c])
        np.testing.assert_array_equal(t[f"traction{c + 1}"], signs[c] * s["time/traction"][:, e, c])
    np.testing.assert_allclose(t["traction_abs"], np.hypot(*s["time/traction"][:, e, :].T), rtol=1e-15)
    assert np.all(t["bound"] == s["g_tau"]) and s["g_tau"] == pytest.approx(0.3)
    assert np.all(t["traction_abs"] <= s["g_tau"] * (1 + 1e-6))     # the traction stays in the friction disk
    assert f"element {e} of /mesh/centroids, mirrored" in out, out


@pytest.mark.parametrize("beta, at", zip([20, 160, 200, 340], [p for p, _ in POINTS]))
def test_quarter_equals_whole_crack(runs, tmp_path, beta, at):
    """Every image of a station and of an element against a whole-crack run of the same case."""
    q, _ = _history(runs["quarter"], tmp_path, beta, at)
    w, out = _history(runs["whole"], tmp_path, beta, at)
    assert "mirrored" not in out
    for col in q:
        np.testing.assert_allclose(q[col], w[col], rtol=0, atol=QUARTER_WHOLE_TOL * np.abs(w[col]).max(), err_msg=col)


def test_refusals_one_line(runs, tmp_path):
    refused(run_script(SCRIPT, runs["free"], "--out", tmp_path / "x"), "not a contact run", "contact section")
    refused(run_script(SCRIPT, tmp_path / "missing.h5"), "no such file")
    refused(run_script(SCRIPT, runs["quarter"], "--at", "0.5", "--out", tmp_path / "x"), "--at 0.5")
    refused(run_script(SCRIPT, runs["quarter"], "--beta", "north", "--out", tmp_path / "x"), "--beta north")
    assert not list(tmp_path.glob("x*"))
