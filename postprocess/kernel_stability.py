"""Where each evaluation of the dynamic kernel coefficients fails: relative error against mpmath vs k2·r.

    python postprocess/kernel_stability.py [--out docs/figures] [--nu 0.25] [--points 400]

Writes OUT/kernel_stability.png and prints the numbers it plots. The coefficients are those of
bie_mpi.bem.kernels, dA = A − A0 and dB = B − B0 (F − F_static = μ/(4πr³)[dA δ + dB r̂r̂]), evaluated by the
series truncated at n = 5, 10, 20, 30 (= N_TERMS) and 60 terms, by the closed form and by the shipped
hybrid (series below SWITCH, closed form above), against the 50-digit mpmath closed form of
bie_mpi.bem.kernel_reference.

Error measure: max(|dA − dA_ref| / |dA_ref|, |dB − dB_ref| / |dB_ref|), each relative to the modulus
of the whole complex coefficient (its real or imaginary part alone passes through zero or is
O(k2r) smaller). It is the remainder, not A = A0 + dA, that is compared: the solver integrates the
static kernel exactly and only F − F_static by quadrature, so the remainder's own relative error is
what reaches the dynamic part of the operator (relative to A the errors would be smaller by |dA|/|A|,
~(k2r)² at small k2r, and would hide the cancellation). |dA_ref|, |dB_ref| > 0 for k2r > 0.

Range 1e-4 ≤ k2r ≤ 200. Every |r| the solver meets lies in the crack, |r| ≤ 2a (a ≥ b); harmonic m is
at wave number m·k2. Without contact only m = 1 is assembled: k2r ≤ 2·k2a ≤ 100 (config.schema allows
k2a ≤ 50; the seed's range k2a ≤ 6 gives 12). With contact harmonic m is assembled only when it has
≥ min_ppw elements per shear wavelength, 2π/(m·k2a·h) ≥ min_ppw with h = √(max element area)/a
(bem.mesh.Mesh.points_per_wavelength, which solvers.harmonics.HarmonicSet compares with min_ppw),
so m·k2r ≤ 4π/(min_ppw·h): 43.5 for the default n_front 256 (h = 0.0289) and min_ppw 10, 65 at
n_front 384 (h = 0.0194), 108 there with min_ppw 6. 200 bounds all of these; only min_ppw < 2.2
on the default mesh (or a finer mesh than memory allows) goes beyond it.

Panel (a): the measured errors, the bound TOL and the switch. Panel (b), why the switch sits where
it does: the rounding floors ε·κ predicted from the size of what each method adds up (κ = Σ|terms| /
|result|; series: Σ_n |c_n| (k2r)^n with all terms to convergence, the alternating terms grow like
(k2r)^n/n! to ~e^{k2r}; closed form: the O(1/(k2r)²) terms of (4/z²)[…] that cancel to O((k2r)²)),
the truncation error of the N_TERMS series (first omitted term), and the measured errors of a
ROUNDING_TERMS-term series (rounding only, so the rise is there whatever n_terms) and of the closed
form. The floors are upper estimates (measured 0.1-0.5 of them, printed). A power law C (k2r)^−p is
fitted to the closed form's error on FIT_RANGE and drawn in panel (a).

What it shows (ν = 0.25, measured): a switch s costs the larger of the closed-form floor at s and the
series floor + truncation below s; the floors cross at k2r ≈ 3.5 (5e-15 predicted), where the 30-term
truncation has already reached ε (at 3.7). SWITCH = 2.5 keeps the series 10^5 below ε in truncation
(1e-20) for a closed-form floor of 1.7e-14 (6e-13 at s = 1); the measured hybrid maximum is 1.5e-15,
just above the switch. The series alone loses 1e-10 by truncation
(10 terms: 0.36; 30: 5.5) and, however many terms, by rounding at k2r ≈ 16; the closed form's
cancellation error grows like (k2r)^−3.97 and passes 1e-10 below k2r ≈ 0.2.
"""
import argparse
import os

from h5input import ROOT  # first: puts the source tree's bie_mpi on sys.path

import bie_mpi  # noqa: E402,F401  (before numpy: picks the PETSc build and BLAS threads)
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.special import gammaln, logsumexp  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.bem.kernels import (N_TERMS, SWITCH, series_coefficients, dynamic_coefficients,  # noqa: E402
                             static_coefficients, wave_ratio)
from bie_mpi.bem.kernel_reference import REL_TOL, reference_coefficients  # noqa: E402

# Range of k2 r: the solver's (see the docstring for the bound 200).
KR_MIN, KR_MAX = 1e-4, 200.0
# The kernel module's accuracy target (bem.kernel_reference.REL_TOL).
TOL = REL_TOL
SERIES_TERMS = (5, 10, 20, N_TERMS, 60)
EPS = np.finfo(float).eps
# Errors below this (exact agreement, 0) are drawn on the axis floor; axis top: 1e3 (no digits left).
DISPLAY_FLOOR = 1e-17
Y_TOP = 1e3
# The closed form's error is pure cancellation here (1e-8 .. 1e2, far above ε, and dA, dB ~ (k2r)²).
FIT_RANGE = (1e-4, 1e-2)
# The fitted law is drawn past the fit range, to where the error has fallen to ~1e-11, to show it holds.
FIT_DRAWN_TO = 0.3
# Terms summed for the series rounding floor: the terms (k2r)^n/n! peak at n ≈ k2r, negligible past e·k2r.
FLOOR_TERMS = int(np.e * KR_MAX) + 60
# Panel (b) range: around the switch, where the two floors cross.
ZOOM = (1e-2, 50.0)
# A series long enough that its truncation is far below its rounding error on ZOOM (first omitted
# term at k2r = 50: <= 1.4e-13 of |dA|, |dB|, where the rounding floor is ~1e3), so that what its
# measured error shows is rounding alone.
ROUNDING_TERMS = 160
# Measured and predicted rounding errors are compared only above this (below, both are ~ε noise).
NOISE = 1e-14


def rel_error(got, ref):
    """max over dA, dB of |got − ref| / |ref| (complex moduli), per point."""
    return np.maximum(np.abs(got[0] - ref[0]) / np.abs(ref[0]), np.abs(got[1] - ref[1]) / np.abs(ref[1]))


def measured(x, nu):
    """{label: relative error (len(x),)} for every method; the reference (dA, dB)."""
    g = wave_ratio(nu)
    ref = np.array([reference_coefficients(xi, nu) for xi in x]).T
    out = {}
    with np.errstate(over="ignore", invalid="ignore"):
        for n in SERIES_TERMS:
            out[f"series, {n} terms"] = rel_error(dynamic_coefficients(x, g, method="series", n_terms=n), ref)
        out["closed form"] = rel_error(dynamic_coefficients(x, g, method="closed"), ref)
        out["hybrid (shipped)"] = rel_error(dynamic_coefficients(x, g), ref)
    return out, ref


def series_abs_terms(x, gamma, n):
    """|c_n| (k2r)^n of dA and dB for orders n (column) at x (row), by logs (n! overflows past 170)."""
    a2, a1, b2, b1 = series_coefficients(n.astype(float), gamma)
    logx = np.log(x)[:, None]
    base = n * logx - gammaln(n + 1.0)
    g = gamma ** n
    with np.errstate(divide="ignore"):  # vanishing coefficients (dB at n = 3) give log 0 = -inf, exp -> 0
        return base + np.log(np.abs(a2 + g * a1)), base + np.log(np.abs(b2 + g * b1))


def rounding_floors(x, nu, ref):
    """(series, closed) predicted rounding errors ε Σ|terms| / |result|, max over dA, dB."""
    g = wave_ratio(nu)
    n = np.arange(2, FLOOR_TERMS + 2)
    la, lb = series_abs_terms(x, g, n)
    series = np.maximum(np.exp(logsumexp(la, axis=1)) / np.abs(ref[0]), np.exp(logsumexp(lb, axis=1)) / np.abs(ref[1]))
    p_abs = lambda t: t * t + 3 * t + 3             # noqa: E731  |terms| of P(z) = z² − 3z + 3
    q_abs = lambda t: ((t + 6) * t + 15) * t + 15   # noqa: E731  |terms| of Q(z) = z³ − 6z² + 15z − 15
    A0, B0 = static_coefficients(nu)
    c = 4.0 / (x * x)
    kappa_a = (2 * (1 + x) + c * (p_abs(x) + p_abs(g * x)) + A0) / np.abs(ref[0])
    kappa_b = (p_abs(x) + c * (q_abs(x) + q_abs(g * x)) + abs(B0)) / np.abs(ref[1])
    return EPS * series, EPS * np.maximum(kappa_a, kappa_b)


def truncation(x, nu, ref, n_terms):
    """First omitted term (order n_terms + 2) of the n_terms series, relative, max over dA, dB."""
    la, lb = series_abs_terms(x, wave_ratio(nu), np.array([n_terms + 2]))
    return np.maximum(np.exp(la[:, 0]) / np.abs(ref[0]), np.exp(lb[:, 0]) / np.abs(ref[1]))


def _leading_run_end(x, ok):
    """Last x of the leading run of ok (NaN if ok[0] is False)."""
    i = len(ok) if ok.all() else int(np.argmin(ok))
    return x[i - 1] if i > 0 else np.nan


def accurate_spans(x, err):
    """(x_hi, x_lo): err <= TOL on all of [KR_MIN, x_hi] and on all of [x_lo, KR_MAX] (NaN if empty)."""
    ok = err <= TOL
    return _leading_run_end(x, ok), _leading_run_end(x[::-1], ok[::-1])


def fit_power(x, err):
    """p, C of err ≈ C x^−p by least squares in log-log on FIT_RANGE."""
    m = (x >= FIT_RANGE[0]) & (x <= FIT_RANGE[1])
    slope, icpt = np.polyfit(np.log10(x[m]), np.log10(err[m]), 1)
    return -slope, 10 ** icpt


def crossing(x, a, b):
    """First x where a (rising) reaches b (falling), NaN if never."""
    above = a >= b
    return x[np.argmax(above)] if above.any() else np.nan


def draw(x, errs, long_series, floors, trunc, p, C, path, nu):
    """Panel (a): measured errors of every method and the fit; panel (b): floors, truncation, measured."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 6.2))
    styles = {f"series, {n} terms": dict(lw=1.2) for n in SERIES_TERMS}
    styles["closed form"] = dict(color="k", lw=1.4)
    styles["hybrid (shipped)"] = dict(color="tab:red", lw=2.2)
    for label, e in errs.items():
        ax.loglog(x, np.maximum(e, DISPLAY_FLOOR), label=label, **styles[label])
    m = (x >= FIT_RANGE[0]) & (x <= FIT_DRAWN_TO)
    ax.loglog(x[m], C * x[m] ** -p, "k:", lw=2, label=f"fit {C:.2g}·(k2r)^−{p:.2f} (closed form)")
    for a in (ax, bx):
        a.axhline(TOL, color="grey", ls="--", lw=1)
        a.axvline(SWITCH, color="tab:red", ls="-.", lw=1)
        a.text(SWITCH * 1.08, 1e-7, f"SWITCH = {SWITCH:g}", color="tab:red", rotation=90, va="bottom")
        a.text(x[0] if a is ax else ZOOM[0], TOL * 2, f"TOL = {TOL:g}", color="grey")
        a.set_ylim(DISPLAY_FLOOR / 2, Y_TOP)
        a.set_xlabel("k2 r")
        a.grid(True, which="major", alpha=0.3)
    ax.set_xlim(KR_MIN, KR_MAX)
    ax.set_ylabel("relative error, max over dA, dB of |·−ref|/|ref|")
    ax.set_title(f"(a) measured against 50-digit mpmath, ν = {nu:g}")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    z = (x >= ZOOM[0]) & (x <= ZOOM[1])
    bx.loglog(x[z], np.maximum(long_series, DISPLAY_FLOOR), color="tab:purple", lw=1, alpha=0.6,
              label=f"measured: series, {ROUNDING_TERMS} terms (no truncation on this range)")
    bx.loglog(x[z], np.maximum(errs["closed form"][z], DISPLAY_FLOOR), color="k", lw=1, alpha=0.6,
              label="measured: closed form")
    bx.loglog(x[z], floors[0][z], color="tab:purple", ls="--", lw=2, label="series rounding floor ε Σ|terms|/|result|")
    bx.loglog(x[z], floors[1][z], color="k", ls="--", lw=2, label="closed-form cancellation floor ε Σ|terms|/|result|")
    bx.loglog(x[z], trunc[z], color="tab:green", ls=":", lw=2, label=f"truncation of the {N_TERMS}-term series")
    bx.set_xlim(*ZOOM)
    bx.set_title("(b) error sources: rounding floors and truncation")
    bx.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "figures"), help="directory of the PNG")
    ap.add_argument("--nu", type=float, default=config.SEED_MATERIAL["nu"], help="Poisson's ratio (default: the seed's)")
    ap.add_argument("--points", type=int, default=400, help="log-spaced k2r points")
    args = ap.parse_args(argv)
    x = np.logspace(np.log10(KR_MIN), np.log10(KR_MAX), args.points)
    errs, ref = measured(x, args.nu)
    floors = rounding_floors(x, args.nu, ref)
    trunc = truncation(x, args.nu, ref, N_TERMS)
    p, C = fit_power(x, errs["closed form"])
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "kernel_stability.png")
    z = (x >= ZOOM[0]) & (x <= ZOOM[1])
    long_series = rel_error(dynamic_coefficients(x[z], wave_ratio(args.nu), method="series", n_terms=ROUNDING_TERMS),
                            ref[:, z])
    draw(x, errs, long_series, floors, trunc, p, C, path, args.nu)

    print(f"nu = {args.nu:g}, {args.points} points on {KR_MIN:g} <= k2r <= {KR_MAX:g}, TOL = {TOL:g}")
    print(f"{'method':<20} {'<=TOL on [1e-4, x]':>19} {'<=TOL on [x, 200]':>18} {'max error':>10} {'at k2r':>8}")
    for label, e in errs.items():
        hi, lo = accurate_spans(x, e)
        print(f"{label:<20} {hi:>19.4g} {lo:>18.4g} {np.nanmax(e):>10.2e} {x[np.nanargmax(e)]:>8.3g}")
    print(f"closed form on {FIT_RANGE[0]:g}..{FIT_RANGE[1]:g}: error ~ {C:.3g} (k2r)^-p, p = {p:.2f}")
    at = np.argmin(np.abs(x - SWITCH))
    print(f"at k2r = {x[at]:.3g}: series rounding floor {floors[0][at]:.2e}, closed-form floor {floors[1][at]:.2e}, "
          f"{N_TERMS}-term truncation {trunc[at]:.2e}")
    print(f"rounding floors cross at k2r = {crossing(x, floors[0], floors[1]):.3g}; {N_TERMS}-term series "
          f"(floor + truncation) meets the closed-form floor at {crossing(x, floors[0] + trunc, floors[1]):.3g}; "
          f"truncation reaches eps at {crossing(x, trunc, np.full_like(x, EPS)):.3g}")
    for name, meas, pred in (("series", long_series, floors[0][z]), ("closed form", errs["closed form"][z], floors[1][z])):
        m = pred > NOISE
        print(f"{name}: measured / predicted rounding error where predicted > {NOISE:g}: median "
              f"{np.median(meas[m] / pred[m]):.2g}, max {np.max(meas[m] / pred[m]):.2g}")
    print(f"{ROUNDING_TERMS}-term series (rounding only): error passes 1e-14, 1e-10, 1e-6 at k2r = "
          + ", ".join(f"{crossing(x[z], long_series, np.full(z.sum(), t)):.3g}" for t in (1e-14, 1e-10, 1e-6)))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
