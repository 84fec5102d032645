"""Stability of the dynamic kernel coefficients over every k2·r the solver meets (1e-4 .. 200, bound in
postprocess/kernel_stability.py): the shipped hybrid holds the kernel target; the series fails by
truncation above its range, the closed form by cancellation below it."""
import functools

import numpy as np
import pytest

from bie_mpi.bem.kernels import N_TERMS, SWITCH, dynamic_coefficients, wave_ratio
from bie_mpi.bem.kernel_reference import REL_TOL, reference_coefficients

NUS = (0.25, 0.4)
# The solver's range of k2 r (|r| <= 2a, resolved harmonics: see postprocess/kernel_stability.py).
KR_MIN, KR_MAX = 1e-4, 200.0
POINTS = 300
# Where the truncated series misses REL_TOL its error is the omitted tail, led by the first omitted
# term n = 12 (10 terms: n = 2 .. 11); n = 13 is orthogonal to it in C (odd n imaginary, even n real)
# and n = 14 changes it by ~(k2r)^2/(13*14), 3.4 % at the switch (measured error/first term 0.979 .. 1.000).
TRUNC_REL = 0.1
# Closed form: 4/z^2 [...] cancels O(1/(k2r)^2) terms to dA, dB = O((k2r)^2), so its rounding error
# relative to them grows like (k2r)^-4; fitted on FIT_RANGE (error 1e-8 .. 1e2, pure cancellation)
# the measured slope is 3.93 (nu 0.25) and 3.94 (0.4); +-0.5 leaves room for the scatter of rounding.
FIT_RANGE = (1e-4, 1e-2)
P_EXPECTED, P_TOL = 4.0, 0.5


@functools.lru_cache(maxsize=None)
def _reference(nu):
    """(x, dA_ref, dB_ref) on the log grid; 50-digit mpmath (~0.05 s per nu)."""
    x = np.logspace(np.log10(KR_MIN), np.log10(KR_MAX), POINTS)
    ref = np.array([reference_coefficients(xi, nu) for xi in x]).T
    return x, ref[0], ref[1]


def _errors(nu, **opts):
    """x and the relative errors (|got - ref| / |ref|, complex moduli) of dA and dB, shape (2, POINTS)."""
    x, ra, rb = _reference(nu)
    with np.errstate(over="ignore", invalid="ignore"):
        dA, dB = dynamic_coefficients(x, wave_ratio(nu), **opts)
    return x, np.array([np.abs(dA - ra) / np.abs(ra), np.abs(dB - rb) / np.abs(rb)])


@pytest.mark.parametrize("nu", NUS)
def test_hybrid_meets_target_over_solver_range(nu):
    x, err = _errors(nu)
    assert err.max() <= REL_TOL, f"max rel. error {err.max():.2e} at k2r = {x[err.max(axis=0).argmax()]:.4g}"


@pytest.mark.parametrize("nu", NUS)
def test_series_fails_by_truncation_and_shipped_terms_reach_switch(nu):
    x, err10 = _errors(nu, method="series", n_terms=10)
    below = x < SWITCH
    bad = (err10 > REL_TOL) & below
    assert bad.any(), "10 terms should miss the target below the switch"
    assert (err10[:, x <= 1e-2] <= REL_TOL).all(), "10 terms should be exact to rounding at small k2r"
    # the failure is truncation: the error is the first omitted term (n = 12) to within TRUNC_FACTOR
    g = wave_ratio(nu)
    first = np.abs(np.subtract(dynamic_coefficients(x, g, method="series", n_terms=11),
                               dynamic_coefficients(x, g, method="series", n_terms=10)))
    _, ref_a, ref_b = _reference(nu)
    ratio = err10[bad] / (first / np.abs([ref_a, ref_b]))[bad]
    assert np.abs(ratio - 1).max() <= TRUNC_REL
    # the shipped N_TERMS reach the switch, and fail above it (hence the closed form there)
    _, err = _errors(nu, method="series", n_terms=N_TERMS)
    assert err[:, below].max() <= REL_TOL
    assert err[:, ~below].max() > REL_TOL


@pytest.mark.parametrize("nu", NUS)
def test_closed_form_cancels_at_small_kr_and_holds_above_switch(nu):
    x, err = _errors(nu, method="closed")
    worst = err.max(axis=0)
    assert worst[x < SWITCH].max() > REL_TOL
    assert worst[x >= SWITCH].max() <= REL_TOL
    m = (x >= FIT_RANGE[0]) & (x <= FIT_RANGE[1])
    p = -np.polyfit(np.log10(x[m]), np.log10(worst[m]), 1)[0]
    assert abs(p - P_EXPECTED) <= P_TOL, f"cancellation error ~ (k2r)^-{p:.2f}"
