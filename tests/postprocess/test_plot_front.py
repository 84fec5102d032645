"""postprocess/plot_front.py on small real runs (solved in this process): the figure, the numbers it
draws (--csv) against the file's /sif datasets, the quarter unfolded to the whole front (each image of
a station holds its ratio; equal to a whole-crack run of the same case), --absolute, and the refusals."""
import h5py
import numpy as np
import pytest

from plot_inputs import (WHOLE, contact_run, floats, merged_sweep, no_contact_run, ok, png_ok, read_csv, refused,
                         run_script)

SCRIPT = "plot_front.py"
# Quarter and whole-crack runs of one case agree to round-off (measured 4e-13 relative here).
QUARTER_WHOLE_TOL = 1e-9
SIF_DATA = ("beta_deg", "KII", "KIII", "KII_static", "KIII_static", "KII_over_static", "KIII_over_static", "KII_t")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("front_runs")
    return {"quarter": no_contact_run(d / "quarter.h5"), "whole": no_contact_run(d / "whole.h5", solver=WHOLE),
            "contact": contact_run(d / "contact.h5")}


def _front(run, tmp_path, *args):
    table = tmp_path / f"{run.stem}{''.join(args)}.csv"
    res = ok(run_script(SCRIPT, run, "--out", tmp_path / run.stem, "--formats", "png", "--csv", table, *args))
    png_ok(tmp_path / f"{run.stem}.png")
    assert str(tmp_path / f"{run.stem}.png") in res.stdout
    t = read_csv(table)
    return {k: floats(v) for k, v in t.items()}


def _sif(run):
    with h5py.File(run, "r") as f:
        return {k: f[f"sif/{k}"][()] for k in SIF_DATA if f"sif/{k}" in f}


def _at(t, beta):
    """Index of the CSV row at β (the stations' images are exact copies of their β)."""
    i = np.flatnonzero(np.isclose(t["beta_deg"], np.mod(beta, 360.0), rtol=0, atol=1e-9))
    assert len(i) == 1, (beta, t["beta_deg"])
    return i[0]


@pytest.mark.parametrize("kind", ["quarter", "contact"])
def test_quarter_unfolded_ratios(runs, tmp_path, kind):
    t, sif = _front(runs[kind], tmp_path), _sif(runs[kind])
    beta = sif["beta_deg"]
    assert len(t["beta_deg"]) == 4 * len(beta)
    assert np.all(np.diff(t["beta_deg"]) > 0) and 0 <= t["beta_deg"][0] and t["beta_deg"][-1] < 360
    for q in ("KII", "KIII"):
        r = t[f"{q}_over_static"]
        for j, b in enumerate(beta):                 # the ratio is even about both axes
            for image in (b, 180 - b, 180 + b, 360 - b):
                assert r[_at(t, image)] == sif[f"{q}_over_static"][j], (q, b, image)
        near = lambda x: r[np.argmin(np.abs((t["beta_deg"] - x + 180) % 360 - 180))]  # noqa: E731
        assert near(180) == near(0) and near(270) == near(90)


def test_quarter_equals_whole_crack(runs, tmp_path):
    drawn = {}
    for args in ((), ("--absolute",)):
        q, w = _front(runs["quarter"], tmp_path, *args), _front(runs["whole"], tmp_path, *args)
        drawn[args] = w
        np.testing.assert_allclose(q["beta_deg"], w["beta_deg"], rtol=0, atol=1e-9)
        for col in set(q) - {"beta_deg"}:
            np.testing.assert_allclose(q[col], w[col], rtol=0, atol=QUARTER_WHOLE_TOL * np.abs(w[col]).max())
    whole = drawn[()]                                 # a whole-crack run is drawn as stored (the plain run above)
    sif = _sif(runs["whole"])
    np.testing.assert_array_equal(whole["beta_deg"], sif["beta_deg"])
    np.testing.assert_array_equal(whole["KII_over_static"], sif["KII_over_static"])


def test_absolute(runs, tmp_path):
    t, sif = _front(runs["quarter"], tmp_path, "--absolute"), _sif(runs["quarter"])
    assert set(t) == {"beta_deg", "abs_KII", "abs_KII_static", "abs_KIII", "abs_KIII_static"}
    for j, b in enumerate(sif["beta_deg"]):
        for image in (b, 180 - b, 180 + b, 360 - b):
            i = _at(t, image)
            assert t["abs_KII"][i] == np.abs(sif["KII"][j]) and t["abs_KIII"][i] == np.abs(sif["KIII"][j])
            assert t["abs_KII_static"][i] == abs(sif["KII_static"][j])
            assert t["abs_KIII_static"][i] == abs(sif["KIII_static"][j])
    # with contact: the max over the period, the stored ratio times the static value, >= every sample
    t, sif = _front(runs["contact"], tmp_path, "--absolute", "--quantity", "KII"), _sif(runs["contact"])
    assert set(t) == {"beta_deg", "abs_KII", "abs_KII_static"}
    first = [_at(t, b) for b in sif["beta_deg"]]
    np.testing.assert_allclose(t["abs_KII"][first], sif["KII_over_static"] * np.abs(sif["KII_static"]), rtol=1e-15)
    assert np.all(t["abs_KII"][first] >= np.abs(sif["KII_t"]).max(axis=0) * (1 - 1e-12))


def test_refusals_one_line(runs, tmp_path):
    refused(run_script(SCRIPT, tmp_path / "missing.h5"), "no such file")
    refused(run_script(SCRIPT, merged_sweep(tmp_path / "merged.h5"), "--out", tmp_path / "x"), "plot_sweep.py")
    with h5py.File(tmp_path / "partial.h5", "w") as f:
        f["mesh/centroids"] = np.zeros((4, 2))
    refused(run_script(SCRIPT, tmp_path / "partial.h5", "--out", tmp_path / "x"), "no /sif/beta_deg")
    with h5py.File(tmp_path / "task.h5", "w") as f:            # a sweep task file: <label>/sif
        f["no_contact/sif/beta_deg"] = np.arange(4.0)
    refused(run_script(SCRIPT, tmp_path / "task.h5", "--out", tmp_path / "x"), "sweep task file", "plot_sweep.py")
    refused(run_script(SCRIPT, runs["quarter"], "--out", tmp_path / "x", "--formats", "jpg"), "--formats")
    assert not list(tmp_path.glob("x*"))
