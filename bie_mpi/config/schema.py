"""The case schema: every key, its default and its allowed range in one table (SCHEMA).

A case is YAML with the sections below (SI units). Keys marked REQUIRED have no default: the
physics of a run must be stated, not assumed. `--set section.key=value` overrides a key after
the file is read (the value is parsed as YAML). Validation errors are one line naming the key,
the value and what is allowed; they are raised as CaseError.
"""
import shlex

REQUIRED = object()
AUTO = "auto"

# mesh.element: piecewise-constant Δu (the seed's elements), or the √-weighted families Δu = w·φ with φ
# constant or quadratic per element (bem.basis, bem.weighted_operator). The shipped cases and the README
# use sqrt_quadratic (the speed-accuracy chart's choice); a case file that does not name the family
# keeps the meaning it had before the families existed (constant), so no old file changes its results.
ELEMENTS = ("sqrt_quadratic", "sqrt_constant", "constant")
# What `auto` gives per family (docs/performance.md, "Element families"; benchmarks/element_families.py):
# sqrt_quadratic converges like h³ and reads K from φ at the front: 72 front elements, one ring and equal
# front pieces give ≤ 0.093 % (penny) and ≤ 0.014 % (a/b = 2) for 0 ≤ k2a ≤ 6 (curvature grading
# lengthens the pieces where the ellipse is flat and costs accuracy there). With friction a harmonic is
# assembled down to min_ppw = 2 elements per wavelength and takes the edge closure (bem.edge) beyond: on
# n_front 72 the harmonics k <= 9 at k2a = 3 (k = 9 at 2.2 per wavelength) gave R within 0.05 % of n_front
# 128 with the same harmonics assembled, every loop converged down to 1.5, and below about 1.2 spurious
# eigenvalues grow (max |λ(H)| 70-320 against 59 static) and a loop diverged at 0.8 (docs/performance.md,
# "The edge closure"). sqrt_constant is exact statically but
# converges slowly (3.4 % at 128); its points were within 0.5 % from 55 per wavelength. Piecewise
# constants keep the first version's setting (256 with the two-mesh extrapolation, 4 rings, grading
# 1, 10 per wavelength: their error is mostly not the wavelength's).
FAMILY_AUTO = {
    "sqrt_quadratic": {"n_front": 72, "band_rings": 1, "front_ratio": 1.0, "front_grading": 0.0, "min_ppw": 2.0,
                       "closure_from": 0},
    "sqrt_constant": {"n_front": 128, "band_rings": 1, "front_ratio": 1.0, "front_grading": 0.0, "min_ppw": 55.0,
                      "closure_from": 0},
    "constant": {"n_front": 256, "band_rings": 4, "front_ratio": 1.0, "front_grading": 1.0, "min_ppw": 10.0,
                 "closure_from": 0},
}
# With contact (or a no-contact curve on the friction runs' mesh) a sqrt_quadratic mesh whose band_rings and
# front_ratio are both auto splits the front ring, where K is read, in two (2 rings of 0.5 × the front piece,
# the interior at 1 ×), and n_front auto falls back to 64 where no smaller mesh assembles every harmonic:
# 618 quadrant points against one ring 72's 624 (docs/performance.md, "The front ring split"). Measured
# (benchmarks/front_split.py, front_split_band.yaml): against the references refined in every knob K_II
# within 0.16 % where one ring 72 is within 0.41 %; bars within 0.5 % at 42 of 64 results over k2a 2.5–6,
# one ring 31; no contact within 0.088 % of the independent values (one ring 72: 0.094 %).
CONTACT_BAND = {"sqrt_quadratic": {"band_rings": 2, "front_ratio": 0.5, "interior_ratio": 1.0, "n_front": 64}}
# contact.closure_from trades accuracy for speed: the √-weighted families' edge closure (bem.edge) is within
# 12-30 % of an assembled K at k·k2a = 6-20, and every harmonic from k = 13 up moved R by <= 0.11 %
# (docs/performance.md §7), so a harmonic k >= closure_from with k·k2a >= EDGE_KS may take it even where the
# mesh would resolve it, and a coarser mesh hold the rest (n_front auto with contact). Measured with 13 over
# the seed sweep: 13 min 21 s against 22 min 17 s, but R moved by up to 0.57 % (penny, kτ 0.3, k2a 2.3, where
# n_front 96 agreed with the run without it to 0.03 %): more than the 0.1 % a harmonic may cost, so auto is 0
# (off) for every family. Piecewise constants' plane-wave closure has no edge: keep 0 there.
EDGE_KS = 10.0
# Without contact a sqrt_quadratic mesh need only resolve the one frequency: n_front auto is the smallest
# of WAVELENGTH_N_FRONTS (the band allowing) with >= WAVELENGTH_PPW elements per shear wavelength at
# load.k2a, else the family's 72. Measured (benchmarks/element_families.py, docs/performance.md, "Element
# families"): every point with >= 12 per wavelength was within 0.036 % of the independent values (n_front
# 24-96, k2a 0-6, both shapes); 40 is the floor for K(β) at 10 stations a quadrant, not for accuracy
# (24 was within 0.02 % at k2a <= 2). With contact the mesh serves every harmonic: the smallest on which every
# harmonic is assembled (validate.wavelength_n_front), else the family's value or CONTACT_BAND's.
WAVELENGTH_N_FRONTS = {"sqrt_quadratic": (40, 48, 56, 64)}
WAVELENGTH_PPW = 12.0

# Keys of earlier versions that are gone, and why (a case naming one is refused with this reason).
# mesh.richardson_n_front extrapolated piecewise constants from two meshes (≤ 0.35 % for k2a ≤ 6 at
# 6.5 s per frequency); one mesh of the default family is within 0.1 % at 0.3-1.2 s, and works with
# friction, where no pair of meshes extrapolated (README, "Element families"; docs/performance.md).
RETIRED = {("mesh", "richardson_n_front"): "retired with the two-mesh extrapolation of piecewise constants: "
                                           "one mesh of mesh.element = sqrt_quadratic is within 0.1 % (README, "
                                           "\"Element families\"); remove the key"}

# n_front = 4096 is ~356 000 quarter elements, a dense matrix of ~8 TB: far beyond any run this
# solver is for, and the largest mesh rank 0 still builds in seconds to tens of seconds before the
# memory check (app.memory) can refuse it.
MAX_N_FRONT = 4096


# Every dimensional input (E, ρ, a, b, τ, q_n) lies in [SI_MIN, SI_MAX]: the outputs are products of
# at most four of them and their inverses (Δu ~ τa/μ, K ~ τ√a, areas a², ω = k2a √(μ/ρ)/a, t = θ/ω),
# so every scale stays within 10^±120 and no step can overflow or underflow a double (10^±308),
# whatever unit system the user chose.
SI_MIN, SI_MAX = 1e-30, 1e30
SI_TEXT = f"[{SI_MIN:g}, {SI_MAX:g}]"


def _si(v):
    return SI_MIN <= v <= SI_MAX


def _shell_words(text):
    """The words of a PETSc option string (shell quoting), or None if it does not parse."""
    try:
        return shlex.split(text)
    except ValueError:
        return None

# section -> key -> (default, type, check, allowed-text); one line each.
SCHEMA = {
    "material": {
        "E": (REQUIRED, float, _si, f"a Young's modulus in {SI_TEXT} [Pa]"),
        "nu": (REQUIRED, float, lambda v: -1.0 < v < 0.5, "a Poisson's ratio in (-1, 0.5)"),
        "rho": (REQUIRED, float, _si, f"a density in {SI_TEXT} [kg/m^3]"),
    },
    "crack": {
        "a": (REQUIRED, float, _si, f"the semi-axis along x1 in {SI_TEXT} [m]"),
        "b": (REQUIRED, float, _si, f"the semi-axis along x2 in {SI_TEXT}, b <= a [m]"),
    },
    "load": {
        "k2a": (REQUIRED, float, lambda v: 0 <= v <= 50, "shear wave number x a in [0, 50] (0 = static)"),
        "tau": (1.0, float, _si, f"the shear traction amplitude on the faces in {SI_TEXT} [Pa]"),
    },
    "mesh": {
        "element": ("constant", str, lambda v: v in ELEMENTS,
                    " | ".join(ELEMENTS) + " (Δu per element: w·quadratic, w·constant, constant)"),
        "n_front": (AUTO, int, lambda v: 16 <= v <= MAX_N_FRONT and v % 4 == 0,
                    f"auto or elements along the whole front: a multiple of 4, 16..{MAX_N_FRONT}"),
        "band_rings": (AUTO, int, lambda v: 1 <= v <= 64, "auto or rings of equal width along the front, 1..64"),
        "front_ratio": (AUTO, float, lambda v: 0.1 <= v <= 4.0, "auto or band ring width / front element length, 0.1..4"),
        "interior_ratio": (AUTO, float, lambda v: 0.1 <= v <= 4.0,
                           "auto (the ring width) or interior element size / front element length, 0.1..4"),
        "front_grading": (AUTO, float, lambda v: 0.0 <= v <= 2.0,
                          "auto or exponent α of the curvature grading of the front pieces (length ∝ κ^−α), 0..2"),
    },
    "solver": {
        "symmetry": ("quarter", str, lambda v: v in ("quarter", "full"), "quarter | full"),
        "sif_method": ("tip", str, lambda v: v in ("tip", "sqrt", "front"), "tip | sqrt | front"),
        "sif_rows": (AUTO, int, lambda v: v == 0 or 2 <= v <= 8,
                     "auto, element rows used by the SIF fit of mesh.element = constant, 2..8, or 0 (none: the "
                     "√-weighted families read K from φ at the front)"),
        "kernel": ("hybrid", str, lambda v: v in ("hybrid", "series", "closed"), "hybrid | series | closed"),
        "near_factor": (3.0, float, lambda v: 0 <= v <= 50, "refined quadrature within this many element sizes, 0..50"),
    },
    "petsc_options": ("", str, lambda v: _shell_words(v) is not None, "a string of PETSc options (shell quoting)"),
    "output": {
        "path": ("results/out.h5", str, lambda v: v.endswith((".h5", ".hdf5")), "a file name ending in .h5"),
    },
    # contact: null (faces free of each other) or a mapping with the keys of CONTACT below.
    "contact": (None, type(None), lambda v: True, "null or a mapping with keys friction, normal_pressure, ..."),
}

# contact.step auto: γ = STEP_AUTO[0] + STEP_AUTO[1]·k2a [μ/a per radian], the scale of the fundamental's operator
# (its static part, plus the plane-wave impedance k2a/2). Measured on 17 tasks of the seed sweep (both shapes, k2a
# 0.2-5.1, kτ 0.02 and 0.3 in lockstep: the larger count is paid): the best of γ = 0.5, 1, 1.5, 2, 3, 4 was 0.5 at
# k2a 0.2-0.4, 1.5 at 1.4-1.5, 2 at 4.0-4.2 and 3 at 4.9-5.1; γ = 1 throughout needed up to 2.2× the iterations
# (docs/performance.md, "The seed sweep").
STEP_AUTO = (0.5, 0.5)
# contact.harmonics auto: (K below k2a, k2a, K from it). The backward difference of the friction law errs by
# ~ πk/(4K) relative in harmonic k, and the top of the spectrum is polluted; on the edge closure a harmonic's K
# grows like √k, so from k2a ≈ 1 (closed harmonics) R moves by 0.1-1 % from K = 16 to 32. From K = 64 the step to
# 128 is <= 0.11 % (both shapes, k2a 2-6, kτ 0.02 and 0.3: benchmarks/results/harmonic_rate_high.json) and the
# finer mesh's step shrinks too (penny k2a 5: 0.54 -> 0.13 %). The extra harmonics are on the closure (the mesh
# assembles the same ones), so they cost loop time only. Below k2a 0.8 every bar was within 0.5 % at K = 16.
HARMONICS_AUTO = (16, 0.8, 64)
# n_front auto assembles every harmonic of at most this many (the mesh does not grow with K beyond it).
MESH_HARMONICS = 16

# contact.lift: the lowest orders the mesh puts on the edge closure are assembled instead on a finer mesh of the
# same family (app.lift, solvers.lifted) with >= LIFT_PPW elements per wavelength at the highest of them. Measured
# on the penny at k2a 5.6 lifting k = 5 (k·k2a 28) from the split n_front 64 (benchmarks/lifted_order.py): on
# n_front 72 (2.14 per wavelength) R moved by +6 % and the harmonic's slip was 170 × the closure's (spurious modes);
# on 96 (2.92) R within 0.07 % of 128's but 4 × the loop's iterations; on 128 (3.88) the run's iterations. With the
# slip fitted (bem.transfer.slip_fit_matrix) 96 takes the run's iterations too, but K_III at kτ 0.3 is 0.095 % short
# of 128's, half that order's closure error (docs/performance.md, "The lifted slip fitted").
LIFT_PPW = 3.85
# ... and at least LIFT_MIN_RATIO × the run's n_front, so that every element of the run's mesh holds enough of the
# finer mesh's points for the least-squares fit of the slip (bem.transfer.slip_fit_matrix: 6 functions per element;
# at 1.5 × at least 6 points per element and a condition number ≤ 80 on both shapes, at 1.33 × singular). An order
# closed by its elements per wavelength (< min_ppw = 2) asks for ≥ 3.85 / 2 × anyway.
LIFT_MIN_RATIO = 1.5
# contact.lift at most LIFT_MAX: measured to converge like the unlifted loop up to 4 lifted orders (the small penny,
# n_front 24, k2a 3: 62 iterations, 71-77 with 1-4 lifted) and with 2 at the seed's scale (the same penny at k2a 5.6,
# k = 5, 7 to n_front 180: 68 / 90 iterations at kτ 0.02 / 0.3). Each further order raises F's n_front, whose LU grows like
# (k·k2a)⁶. (With the slip sampled at C's points instead of fitted, two lifted orders had taken 2768 iterations.)
LIFT_MAX = 4
# The contact section when the faces are pressed together and interact by Coulomb friction.
CONTACT = {
    "friction": (REQUIRED, float, lambda v: 0 <= v <= 100, "the friction coefficient k_tau in [0, 100]"),
    "normal_pressure": (REQUIRED, float, _si, f"the constant pressure q_n pressing the faces in {SI_TEXT} [Pa]"),
    "harmonics": (AUTO, int, lambda v: 1 <= v <= 256,
                  f"auto ({HARMONICS_AUTO[0]} below k2a {HARMONICS_AUTO[1]:g}, else {HARMONICS_AUTO[2]}) or the odd "
                  "harmonics retained (k = 1, 3, ..., 2n-1), 1..256"),
    "tol": (1e-8, float, lambda v: 1e-14 <= v <= 1e-2, "constraint residual max|y - q|/g to stop at, 1e-14..1e-2"),
    "max_iter": (3000, int, lambda v: 1 <= v <= 10 ** 6, "projection iterations at most, 1..1e6"),
    "step": (AUTO, float, lambda v: 1e-4 <= v <= 1e4,
             "auto (0.5 + k2a/2) or the Douglas-Rachford step gamma [mu/a per radian], 1e-4..1e4"),
    "min_ppw": (AUTO, float, lambda v: 0 <= v <= 100,
                "auto or elements per wavelength below which a harmonic takes the impedance closure, 0..100"),
    "closure_from": (AUTO, int, lambda v: 0 <= v <= 127,
                     "auto or the harmonic order from which a harmonic with k*k2a >= EDGE_KS takes the closure "
                     "although the mesh resolves it (0: never), 0..127"),
    "lift": (0, int, lambda v: 0 <= v <= LIFT_MAX,
             f"how many of the lowest orders on the edge closure are assembled on a finer mesh instead "
             f"(app.lift; the √-weighted families), 0..{LIFT_MAX}"),
    "anderson": (5, int, lambda v: 0 <= v <= 50, "Anderson mixing memory (0 = plain iteration), 0..50"),
    "report_every": (50, int, lambda v: v >= 1, "print the residual every n-th iteration (and the last), >= 1"),
    "error_estimate": ("none", str, lambda v: v in ("none", "refine"),
                       "none, or refine (the error of max|K|/K_st from 2K harmonics and n_front x 4/3: app.estimate)"),
}


class CaseError(ValueError):
    """A case that cannot run; str() is the one-line message for the user."""


# The material of the seed's numerical section (§4), as in cases/*.yaml: benchmarks and tests build
# their cases on it.
SEED_MATERIAL = {"E": 200.0e9, "nu": 0.25, "rho": 7800.0}


def default(section, key):
    """The default of one key, read from the table (e.g. default("mesh", "n_front") = 256)."""
    return (CONTACT if section == "contact" else SCHEMA[section])[key][0]


def defaults():
    """The case with every default filled in (REQUIRED keys left out)."""
    out = {}
    for sec, spec in SCHEMA.items():
        if isinstance(spec, dict):
            out[sec] = {k: v[0] for k, v in spec.items() if v[0] is not REQUIRED}
        else:
            out[sec] = spec[0]
    return out
