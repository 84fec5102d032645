"""Tests of bie_mpi.results.sif: static references, tip factors, the tip estimator on synthetic data, even_extrapolate."""
import numpy as np
import pytest

from bie_mpi.bem.mesh import build_quarter, front_foot, full_from_quarter
from bie_mpi.results.sif import FrontStations, even_extrapolate, static_sif, tip_factors

NU = 0.25
# The reference README prints 6 decimals: the rounding is at most 5e-7.
README_TOL = 6e-7
# lim aspect → 1: K depends smoothly on b/a (dK/d(b/a) = O(1)), so |K(1−ε) − K(1)|/|K(1)| must be
# O(ε); allow 2ε (measured 0.9ε at ε = 1e-3) plus a floor of 1e-8 relative for rounding (a pure
# closed-form function should do far better; 1e-8 still covers the ~eps_machine/k² cancellation in
# B = (k² − ν)E + ν k′²K down to k² ~ 1e-8). Measured: 3.7e-9 at ε = 1e-9, but 6e-7 at ε = 1e-11 and
# 1.6e-3 at ε = 1e-14 — static_sif switches to the penny limit only below k² = 1e-14.
CONTINUITY_SLOPE = 2.0
CONTINUITY_FLOOR = 1e-8
# ρ_0 = √(π/2): the brief's tolerance; Richardson-extrapolated tip_factors agree with n=4000 to ~2e-9.
RHO0_TOL = 1e-8
# Synthetic data built exactly in the estimator's model: only rounding remains.
SYNTH_TOL = 1e-11
# even_extrapolate is an exact 2×2 solve.
EXTRAP_TOL = 1e-12


# --- static references -------------------------------------------------------------------------

@pytest.mark.parametrize("aspect, kii0, kiii90", [(1.0, 1.289576, -0.967182), (0.5, 0.897827, -0.952289)])
def test_static_readme_values(aspect, kii0, kiii90):
    k2, _ = static_sif(0.0, aspect, NU)
    _, k3 = static_sif(np.pi / 2, aspect, NU)
    assert abs(k2 - kii0) < README_TOL
    assert abs(k3 - kiii90) < README_TOL


def test_static_penny_closed_form_all_angles():
    th = np.linspace(0, 2 * np.pi, 37)
    k2, k3 = static_sif(th, 1.0, NU)
    c = 4 / np.sqrt(np.pi) / (2 - NU)
    np.testing.assert_allclose(k2, c * np.cos(th), atol=1e-14)
    np.testing.assert_allclose(k3, -(1 - NU) * c * np.sin(th), atol=1e-14)


def test_static_ellipse_a2_from_elliptic_integrals():
    """Independent evaluation with the README's K, E values (rounded to 6 decimals)."""
    k2, kp, K, E = 0.75, 0.5, 2.156516, 1.211056
    B = (k2 - NU) * E + NU * kp ** 2 * K
    assert B == pytest.approx(0.740310, abs=1e-6)
    beta = np.linspace(0, np.pi / 2, 7)
    g = (np.sin(beta) ** 2 + kp ** 2 * np.cos(beta) ** 2) ** 0.25
    ref2 = k2 * np.sqrt(np.pi * kp) * kp * np.cos(beta) / (B * g)
    ref3 = -(1 - NU) * k2 * np.sqrt(np.pi * kp) * np.sin(beta) / (B * g)
    got2, got3 = static_sif(beta, 0.5, NU)
    np.testing.assert_allclose(got2, ref2, rtol=3e-6, atol=1e-12)
    np.testing.assert_allclose(got3, ref3, rtol=3e-6)


def test_static_scales_with_tau():
    k2, k3 = static_sif(0.3, 0.6, NU, tau=2.5)
    r2, r3 = static_sif(0.3, 0.6, NU)
    assert k2 == pytest.approx(2.5 * r2, rel=1e-15) and k3 == pytest.approx(2.5 * r3, rel=1e-15)


@pytest.mark.parametrize("eps", [1e-2, 1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-12, 1e-13, 3e-14, 1e-14])
def test_static_continuous_as_aspect_to_one(eps):
    beta = np.array([0.0, 0.4, np.pi / 2])
    p2, p3 = static_sif(beta, 1.0, NU)
    k2, k3 = static_sif(beta, 1.0 - eps, NU)
    bound = CONTINUITY_SLOPE * eps + CONTINUITY_FLOOR
    assert np.all(np.abs(k2[:2] - p2[:2]) <= bound * np.abs(p2[:2]))
    assert np.all(np.abs(k3[1:] - p3[1:]) <= bound * np.abs(p3[1:]))


# --- tip factors -------------------------------------------------------------------------------

def test_tip_factor_front_row_is_sqrt_pi_over_2():
    assert abs(tip_factors(6)[0] - np.sqrt(np.pi / 2)) < RHO0_TOL


def test_tip_factors_decrease_to_one():
    rho = np.array(tip_factors(8))
    assert np.all(np.diff(rho) < 0)
    assert np.all(rho > 1)
    # README: row k is ~ (1 + 0.125/(k + ½)) × exact, so (ρ_k − 1)(k + ½) stays ~0.125 → ρ_k → 1
    k = np.arange(8)
    np.testing.assert_allclose((rho - 1) * (k + 0.5), 0.125, rtol=0.05)
    # prefixes agree (the first m factors do not depend on how many are asked for)
    np.testing.assert_array_equal(tip_factors(4), tip_factors(8)[:4])


def test_tip_factors_converged_in_n():
    np.testing.assert_allclose(tip_factors(6, n=4000), tip_factors(6), atol=RHO0_TOL)


# --- the tip estimator on synthetic Δu ---------------------------------------------------------

def synthetic_du(mesh, rows, cn, ct, cn1, ct1):
    """Δu with Δu·n = ρ_k √d (cn + cn1 d), Δu·t = ρ_k √d (ct + ct1 d) in rows k < `rows` of each station."""
    st = FrontStations(mesh, rows)
    rho = np.array(tip_factors(rows))
    du = np.full((mesh.n, 2), np.nan + 0j)
    for s in range(st.index.shape[0]):
        for k in range(rows):
            e = st.index[s, k]
            d, _, n = front_foot(mesh.centroids[e:e + 1], mesh.aspect)
            d, n = d[0], n[0]
            un = rho[k] * np.sqrt(d) * (cn[s] + cn1[s] * d)
            ut = rho[k] * np.sqrt(d) * (ct[s] + ct1[s] * d)
            t = np.array([-n[1], n[0]])
            du[e] = un * n + ut * t
    return st, du


@pytest.mark.parametrize("aspect,nf,rows,full", [(1.0, 64, 4, False), (0.5, 192, 3, False),
                                                 (0.7, 128, 4, True), (1.0, 64, 2, False)])
def test_tip_estimator_exact_on_model(aspect, nf, rows, full):
    mesh = build_quarter(aspect, nf, 4, 1.0)
    if full:
        mesh = full_from_quarter(mesh)
    n_st = FrontStations(mesh, rows).index.shape[0]
    rng = np.random.default_rng(3)
    c = [rng.normal(size=n_st) + 1j * rng.normal(size=n_st) for _ in range(4)]
    st, du = synthetic_du(mesh, rows, *c)
    k2, k3 = st.sif(du, NU, "tip")
    np.testing.assert_allclose(k2, np.sqrt(2 * np.pi) / (4 * (1 - NU)) * c[0], rtol=SYNTH_TOL, atol=SYNTH_TOL)
    np.testing.assert_allclose(k3, np.sqrt(2 * np.pi) / 4 * c[1], rtol=SYNTH_TOL, atol=SYNTH_TOL)
    assert np.all(np.isfinite(k2)) and np.all(np.isfinite(k3))


def test_other_estimators_are_biased_on_model():
    """'front' reads ρ_0 √d_0 (c + c' d_0)/√d_0: it is off by ρ_0 = 1.2533 — the +25 % bias."""
    mesh = build_quarter(1.0, 64, 4, 1.0)
    n_st = FrontStations(mesh, 4).index.shape[0]
    ones, zeros = np.ones(n_st), np.zeros(n_st)
    st, du = synthetic_du(mesh, 4, ones, ones, zeros, zeros)
    k2, _ = st.sif(du, NU, "front")
    np.testing.assert_allclose(k2 / (np.sqrt(2 * np.pi) / (4 * (1 - NU))), tip_factors(1)[0], rtol=SYNTH_TOL)
    with pytest.raises(ValueError):
        st.sif(du, NU, "nope")


def test_front_stations_rows_limited_by_band():
    mesh = build_quarter(1.0, 64, 4, 1.0)
    with pytest.raises(ValueError, match="sif_rows"):
        FrontStations(mesh, 5)


def test_front_stations_cover_the_quadrant():
    mesh = build_quarter(1.0, 64, 4, 1.0)
    st = FrontStations(mesh, 4)
    assert st.index.shape == (16, 4) and np.all(st.index >= 0)
    assert np.all((st.beta > 0) & (st.beta < np.pi / 2))
    full = FrontStations(full_from_quarter(mesh), 4)
    assert full.index.shape == (64, 4) and np.all(full.index >= 0)
    assert len(np.unique(np.round(full.beta, 9))) == 64


# --- even_extrapolate --------------------------------------------------------------------------

@pytest.mark.parametrize("x0", [0.0, np.pi / 2, 0.3])
def test_even_extrapolate_exact_for_even_quadratic(x0):
    rng = np.random.default_rng(4)
    x = x0 + rng.uniform(0.01, 0.5, 9) * rng.choice([-1, 1], 9)
    c0, c2 = 1.7, -0.45
    y = c0 + c2 * (x - x0) ** 2
    assert abs(even_extrapolate(x, y, x0) - c0) < EXTRAP_TOL


def test_even_extrapolate_uses_the_two_nearest_samples():
    x = np.array([0.5, 0.1, 0.2, 0.9])
    y = np.array([100.0, 1.0 + 0.01, 1.0 + 0.04, -50.0])   # only x = 0.1, 0.2 lie on 1 + x²
    assert abs(even_extrapolate(x, y, 0.0) - 1.0) < EXTRAP_TOL


def test_complete_elliptic_against_scipy():
    """The AGM's K(m), E(m) (static SIFs of Kassir–Sih) against scipy.special over the parameters a crack
    meets (a/b up to 1000: m = 1 − 1e-6), and its limits K(0) = E(0) = π/2; bound a few roundings."""
    from scipy.special import ellipe, ellipk
    from bie_mpi.results.sif import complete_elliptic
    m = np.concatenate([np.linspace(0.0, 0.999, 101), [1 - 1e-6, 1 - 1e-9]])
    K, E = np.vectorize(complete_elliptic)(m)
    assert np.max(np.abs(K / ellipk(m) - 1)) < 1e-14
    assert np.max(np.abs(E / ellipe(m) - 1)) < 1e-14
    assert complete_elliptic(0.0) == (np.pi / 2, np.pi / 2)
