"""Dynamic penny (normal SV incidence, no contact): reference values, smoothness and convergence of
|K|/K_static in k2a, and the kernel choice (in-process solves on COMM_SELF)."""
import numpy as np
import pytest
import yaml
from scipy.interpolate import CubicSpline

import bie_mpi  # noqa: F401
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config as casemod  # noqa: E402
from bie_mpi.bem.operator import Operator  # noqa: E402
from bie_mpi.app.drivers import solve_case  # noqa: E402
from mpi_util import REPO_ROOT  # noqa: E402

# Against the independent semi-analytical values (README table), the speed-accuracy issue's 0.5 % in
# the default setting (n_front 256 extrapolated with 176, tip on 2 rows); measured: K_II −0.18 % /
# −0.19 %, K_III −0.03 % / −0.04 % at k2a = 1 / 2 (256 alone, tip on 4 rows: −0.14 % / −0.34 %,
# +0.37 % / +0.20 %). The static end of the n_front 96 curve keeps the core issue's 1 % (CURVE_STATIC_TOL).
REF_TOL = 0.005
CURVE_STATIC_TOL = 0.01
REFERENCE = {1.0: (1.1426, 1.1371), 2.0: (1.2356, 1.1795)}   # k2a: (|K_II|/K_st, |K_III|/K_st)
# README: for the penny the ratio does not depend on θ. Spread (max − min)/value of the station ratios
# in the default setting: measured 2.0e-8 / 1.4e-8 (k2a = 1) and 3.8e-8 / 1.8e-8 (k2a = 2): the band is
# identical at every station of a penny, the rest is the spline carrying the coarse mesh's K to the
# fine stations (one mesh alone: below 7e-10); bound 1e-6.
THETA_SPREAD_TOL = 1e-6
# Curve k2a = 0, 0.5, ..., 6 on n_front = 96.
K2A = np.arange(0.0, 6.0 + 1e-9, 0.5)
# Second differences |f[i−1] − 2f[i] + f[i+1]| relative to |f[i]|: measured max 0.274 (K_II) and 0.274
# (K_III) on n_front 64, 96 and 160 alike (the curvature is physical: the peak near k2a = 1.5 and the
# dip near 3.5), so a spurious spike of a few % on one mesh would push it over 0.35.
SECOND_DIFF_TOL = 0.35
# Stronger smoothness check: a cubic spline through the 0.5-step samples must predict independently
# solved midpoints k2a = 0.25, ..., 5.75; measured worst 0.56 % (K_II), 0.89 % (K_III); bound 2 %.
MIDPOINT_TOL = 0.02
# n_front 96 vs 128, every k2a: measured worst 0.70 % (K_II, k2a = 6) and 1.6 % (K_III, k2a = 4.5):
# the error grows with k2a (fewer elements per wavelength). Bound 2.5 %. (96 vs 160 was measured 1.1 % and
# 2.4 %; 128 takes half the time of 160, 28 s here.)
REFINE_TOL = 0.025
# Hybrid vs closed-form kernel at k2a = 3, relative to max |K|: the closed form cancels like
# ~10 eps/(k2 r)^4 at the small k2 r of the self and near-element quadrature points (kernels.py),
# measured 1.3e-8 (n_front 64) and 1.1e-7 (128), growing with refinement; the hybrid is the fix.
KERNEL_CLOSED_TOL = 1e-6
# hybrid vs pure series at k2a = 3 (they share the series below SWITCH = 2.5): measured 1.3e-12.
KERNEL_SERIES_TOL = 1e-10

_cache = {}


def solve(n_front, k2a, **solver):
    """The solve of the validated case, cached by that case: settings spelled out at their default value
    (kernel="hybrid") are the same case, solved once."""
    raw = yaml.safe_load((REPO_ROOT / "tests" / "cases" / "penny_constant.yaml").read_text())
    raw["mesh"]["n_front"] = n_front
    raw["load"]["k2a"] = float(k2a)
    raw["solver"].update(solver)
    case = casemod.validate(raw)
    key = yaml.safe_dump(case, sort_keys=True)
    if key not in _cache:
        _cache[key] = solve_case(case, MPI.COMM_SELF)
    return _cache[key]


def ratios(groups):
    a = groups["sif"][1]
    return np.array([a["KII_max_over_static_beta0"], a["KIII_max_over_static_beta90"]])


def curve(n_front, ks=K2A):
    return np.array([ratios(solve(n_front, k)) for k in ks])


# --- reference values in the default setting ------------------------------------------------------

@pytest.mark.parametrize("k2a", sorted(REFERENCE))
def test_default_setting_reference_values(k2a):
    raw = yaml.safe_load((REPO_ROOT / "tests" / "cases" / "penny_constant.yaml").read_text())
    nf = raw["mesh"]["n_front"]
    assert nf == 256
    r = ratios(solve(nf, k2a))
    ref = np.array(REFERENCE[k2a])
    err = r / ref - 1
    assert abs(err[0]) < REF_TOL, f"|K_II|/K_st = {r[0]:.5f} vs {ref[0]} ({err[0]:+.3%})"
    assert abs(err[1]) < REF_TOL, f"|K_III|/K_st = {r[1]:.5f} vs {ref[1]} ({err[1]:+.3%})"


@pytest.mark.parametrize("k2a", sorted(REFERENCE))
def test_default_setting_ratio_independent_of_theta(k2a):
    ds, attrs = solve(256, k2a)["sif"]
    for key, attr in (("KII_over_static", "KII_max_over_static_beta0"),
                      ("KIII_over_static", "KIII_max_over_static_beta90")):
        r = ds[key]
        assert np.all(np.isfinite(r))
        assert (r.max() - r.min()) / attrs[attr] < THETA_SPREAD_TOL, (key, r.min(), r.max())


def test_dynamic_solution_is_complex():
    g = solve(96, 1.0)
    du = g["solution"][0]["du"]
    assert np.abs(du.imag).max() > 1e-3 * np.abs(du.real).max()
    assert g["solution"][1]["k2a"] == 1.0
    assert g["solution"][1]["omega"] == pytest.approx(1.0 * np.sqrt(80e9 / 7800.0))


# --- the curve in k2a --------------------------------------------------------------------------

def test_curve_starts_at_static_and_is_smooth():
    c = curve(96)
    assert np.all(np.isfinite(c)) and np.all(c > 0)
    # k2a = 0 is the static solution: the ratio is the static SIF error (< 1 %)
    assert np.all(np.abs(c[0] - 1) < CURVE_STATIC_TOL)
    d2 = np.abs(c[2:] - 2 * c[1:-1] + c[:-2]) / np.abs(c[1:-1])
    assert d2.max() < SECOND_DIFF_TOL, d2.max(axis=0)


def test_curve_midpoints_follow_spline():
    c = curve(96)
    mid = K2A[:-1] + 0.25
    m = curve(96, mid)
    pred = CubicSpline(K2A, c, axis=0)(mid)
    rel = np.abs(pred - m) / np.abs(m)
    assert rel.max() < MIDPOINT_TOL, rel.max(axis=0)


def test_curve_converges_under_refinement():
    c64, c96, c128 = curve(64), curve(96), curve(128)
    rel = np.abs(c128 - c96) / np.abs(c128)
    assert rel.max() < REFINE_TOL, rel.max(axis=0)
    d_coarse = np.abs(c96 - c64).mean(axis=0)     # measured 0.0051 / 0.0137 (K_II / K_III)
    d_fine = np.abs(c128 - c96).mean(axis=0)      # 0.0017 / 0.0050
    assert np.all(d_fine < d_coarse), (d_coarse, d_fine)


# --- kernel choice -----------------------------------------------------------------------------

def _kernel_diff(nf, kernel):
    a = solve(nf, 3.0, kernel="hybrid")["sif"][0]
    b = solve(nf, 3.0, kernel=kernel)["sif"][0]
    return max(np.abs(a[q] - b[q]).max() / np.abs(a[q]).max() for q in ("KII", "KIII"))


@pytest.mark.parametrize("nf", [64, 128])
def test_kernel_hybrid_vs_closed(nf):
    diff = _kernel_diff(nf, "closed")
    assert diff < KERNEL_CLOSED_TOL, f"hybrid vs closed: {diff:.3g} relative to max |K|"


@pytest.mark.parametrize("nf", [64, 128])
def test_kernel_hybrid_vs_series(nf):
    diff = _kernel_diff(nf, "series")
    assert diff < KERNEL_SERIES_TOL, f"hybrid vs series: {diff:.3g} relative to max |K|"


def test_harmonics_sharing_static_rows_give_the_same_blocks():
    """Setting.operator with contact shares the static part of each row chunk between harmonics
    (computed once): the blocks equal those of independent operators, bit for bit."""
    from bie_mpi.app.setting import Setting
    raw = yaml.safe_load((REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml").read_text())
    raw["mesh"] = {"n_front": 64}
    st = Setting(casemod.validate(raw))
    assert st.static_cache == {}
    lo, hi = 10, 90
    for k in (1, 3):
        shared = st.operator(k).block(lo, hi)
        alone = Operator(st.mesh, k * st.k2a, st.mat.nu).block(lo, hi)
        np.testing.assert_array_equal(shared, alone)
    assert st.static_cache
    st.release_static()
    assert not st.static_cache


def test_weighted_harmonics_sharing_geometry_give_the_same_blocks():
    """The √-weighted family keeps its column rules and the near pairs' dynamic rays in the static
    cache (geometry, no frequency): the blocks of later harmonics equal those of independent operators,
    bit for bit, and the second harmonic builds no new geometry."""
    from bie_mpi.app.setting import Setting
    from bie_mpi.bem.weighted_operator import WeightedOperator
    raw = yaml.safe_load((REPO_ROOT / "tests" / "cases" / "penny_friction_constant.yaml").read_text())
    raw["mesh"], raw["solver"] = {"element": "sqrt_quadratic", "n_front": 32}, {"symmetry": "quarter"}
    st = Setting(casemod.validate(raw))
    lo, hi = 5, 70
    for k in (1, 3):
        shared = st.operator(k).block(lo, hi)
        if k == 1:
            kept = {key: id(v) for key, v in st.static_cache.items()}
        alone = WeightedOperator(st.mesh, k * st.k2a, st.mat.nu, st.basis).block(lo, hi)
        np.testing.assert_array_equal(shared, alone)
    assert any(key[0] == "dynamic rays" for key in kept) and ("columns", True) in kept
    assert {key: id(v) for key, v in st.static_cache.items()} == kept
