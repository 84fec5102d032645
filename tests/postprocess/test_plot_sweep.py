"""postprocess/plot_sweep.py (and postprocess/figs3to6.py, its wrapper) on a synthetic merged sweep
file with a/b = 1.5, friction 0.1 and an extra level (mesh.n_front): the figure, the numbers it draws
(--csv) against the file's datasets, the filters, and the one-line refusals."""
import h5py
import numpy as np
import pytest

from plot_inputs import (SWEEP_ASPECTS, SWEEP_FRICTION, SWEEP_K2A, SWEEP_LEVELS, UNCONVERGED, floats, merged_sweep,
                         ok, png_ok, read_csv, refused, run_script)

SCRIPT = "plot_sweep.py"
QUANTITY_DATA = {"KII": "KII_over_static_beta0", "KIII": "KIII_over_static_beta90"}
# One panel is 5 x 3.6 in at 120 dpi: 600 x 432 px.
PANEL_PX = (432, 600)


@pytest.fixture(scope="module")
def merged(tmp_path_factory):
    return merged_sweep(tmp_path_factory.mktemp("sweep") / "merged.h5")


def _curve(merged, ab, n_front, friction):
    label = "no_contact" if friction is None else f"k_tau={friction:g}"
    with h5py.File(merged, "r") as f:
        g = f[f"curves/a_over_b={ab:g}/mesh.n_front={n_front}/{label}"]
        return {k: g[k][()] for k in ("k2a", "converged", "task", *QUANTITY_DATA.values())}


def _rows(table, ab, n_front, friction, quantity):
    want = (f"{ab:g}", f"mesh.n_front={n_front}", "none" if friction is None else repr(friction), quantity)
    keys = ("a_over_b", "levels", "friction", "quantity")
    return [i for i in range(len(table["k2a"])) if tuple(table[k][i] for k in keys) == want]


def _check_curve(table, merged, ab, n_front, friction, quantity):
    """The CSV's points of one curve are the file's datasets, sorted by k2a."""
    rows = _rows(table, ab, n_front, friction, quantity)
    c = _curve(merged, ab, n_front, friction)
    order = np.argsort(c["k2a"])
    assert len(rows) == len(SWEEP_K2A)
    np.testing.assert_array_equal(floats(table["k2a"][i] for i in rows), c["k2a"][order])
    np.testing.assert_array_equal(floats(table["value"][i] for i in rows), c[QUANTITY_DATA[quantity]][order])
    assert [int(table["converged"][i]) for i in rows] == [int(x) for x in c["converged"][order]]
    assert [int(table["task"][i]) for i in rows] == [int(x) for x in c["task"][order]]


def test_every_curve_drawn_with_the_file_numbers(merged, tmp_path):
    out, table = tmp_path / "all", tmp_path / "all.csv"
    res = ok(run_script(SCRIPT, merged, "--out", out, "--csv", table))
    png_ok(tmp_path / "all.png", (2 * PANEL_PX[0], 2 * PANEL_PX[1]))     # 2 a/b rows x 2 quantities
    assert (tmp_path / "all.pdf").is_file() and str(tmp_path / "all.png") in res.stdout
    t = read_csv(table)
    n_curves = len(SWEEP_ASPECTS) * len(SWEEP_LEVELS) * len(SWEEP_FRICTION)
    assert len(t["k2a"]) == n_curves * 2 * len(SWEEP_K2A)
    for ab in SWEEP_ASPECTS:
        for n in SWEEP_LEVELS:
            for fr in SWEEP_FRICTION:
                for q in QUANTITY_DATA:
                    _check_curve(t, merged, ab, n, fr, q)
    ab, n, fr, j = UNCONVERGED
    assert f"a/b = {ab:g}, KII: k\u03c4 = {fr:g}, mesh.n_front = {n}: friction loop not converged at " \
           f"k2a = {SWEEP_K2A[j]:g}" in res.stdout, res.stdout


def test_filters_choose_the_curves(merged, tmp_path):
    table = tmp_path / "f.csv"
    ok(run_script(SCRIPT, merged, "--aspect", "1.5", "--friction", "0.1,none", "--quantity", "KIII",
                  "--where", "mesh.n_front=128", "--out", tmp_path / "f", "--formats", "png", "--csv", table))
    png_ok(tmp_path / "f.png", PANEL_PX)
    assert not (tmp_path / "f.pdf").exists()
    t = read_csv(table)
    assert set(t["a_over_b"]) == {"1.5"} and set(t["quantity"]) == {"KIII"}
    assert set(t["levels"]) == {"mesh.n_front=128"} and set(t["friction"]) == {"none", "0.1"}
    for fr in SWEEP_FRICTION:
        _check_curve(t, merged, 1.5, 128, fr, "KIII")
    ok(run_script(SCRIPT, merged, "--friction", "0.1", "--csv", tmp_path / "g.csv", "--out", tmp_path / "g",
                  "--formats", "png"))
    t = read_csv(tmp_path / "g.csv")
    assert set(t["friction"]) == {"0.1"} and set(t["a_over_b"]) == {"1", "1.5"}


def test_separate_files_per_panel(merged, tmp_path):
    res = ok(run_script(SCRIPT, merged, "--separate", "--out", tmp_path / "s", "--formats", "png"))
    for ab in ("1", "1.5"):
        for q in QUANTITY_DATA:
            path = tmp_path / f"s_ab{ab}_{q}.png"
            png_ok(path, PANEL_PX)
            assert str(path) in res.stdout


def test_refusals_one_line(merged, tmp_path):
    refused(run_script(SCRIPT, tmp_path / "missing.h5"), "no such file")
    (tmp_path / "text.h5").write_text("not hdf5")
    refused(run_script(SCRIPT, tmp_path / "text.h5"), "not an HDF5 file")
    with h5py.File(tmp_path / "run.h5", "w") as f:
        f["sif/beta_deg"] = np.arange(4.0)
    refused(run_script(SCRIPT, tmp_path / "run.h5", "--out", tmp_path / "x"), "no /curves")
    refused(run_script(SCRIPT, merged, "--aspect", "3", "--out", tmp_path / "x"), "no curve matches", "a/b = 1, 1.5")
    refused(run_script(SCRIPT, merged, "--friction", "0.3,high", "--out", tmp_path / "x"), "--friction", "'high'")
    refused(run_script(SCRIPT, merged, "--where", "n_front", "--out", tmp_path / "x"), "--where")
    refused(run_script(SCRIPT, merged, "--formats", "gif", "--out", tmp_path / "x"), "--formats")
    assert not list(tmp_path.glob("x*"))


def test_figs3to6_draws_the_seed_aspects_it_finds(merged, tmp_path):
    """The wrapper draws Figs 3 and 4 (a/b = 1, every curve of the extra level named) and skips 5, 6."""
    res = ok(run_script("figs3to6.py", merged, "--out", tmp_path / "figs"))
    for stem in ("fig3_KII_ab1", "fig4_KIII_ab1"):
        png_ok(tmp_path / "figs" / f"{stem}.png", PANEL_PX)
        assert (tmp_path / "figs" / f"{stem}.pdf").is_file()
    assert not (tmp_path / "figs" / "fig5_KII_ab2.png").exists()
    assert "skipped Fig. 5 (fig5_KII_ab2): no a/b = 2 in the file (has 1, 1.5)" in res.stdout, res.stdout
    with h5py.File(merged, "r") as src, h5py.File(tmp_path / "only15.h5", "w") as f:
        src.copy(src["curves/a_over_b=1.5"], f.require_group("curves"), "a_over_b=1.5")
    refused(run_script("figs3to6.py", tmp_path / "only15.h5", "--out", tmp_path / "none"),
            "no curves for a/b = 1 or 2", "has a/b = 1.5")
