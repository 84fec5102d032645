"""The case file: every key, its default and its allowed range in one table (SCHEMA).

A case is YAML with the sections below (SI units). Keys marked REQUIRED have no default: the
physics of a run must be stated, not assumed. `--set section.key=value` overrides a key after
the file is read (the value is parsed as YAML). Validation errors are one line naming the key,
the value and what is allowed; they are raised as CaseError.
"""
import difflib
import math
import os
import shlex

import yaml

from . import mesh as meshmod

REQUIRED = object()
AUTO = "auto"

# mesh.richardson_n_front: auto turns the two-mesh extrapolation on without contact from this
# n_front up, with the coarse mesh at AUTO_COARSE of it (176 for 256: |SIF error| <= 0.24 % for
# 0 <= k2a <= 6, a/b = 1 and 2, docs/performance.md section 2). Coarser pairs are not asymptotic
# enough to extrapolate (and with friction no pair is: benchmarks/contact_mesh.py); nor is a coarse
# mesh too coarse for the band (mesh.min_n_front): then auto is one mesh.
AUTO_MIN_N_FRONT = 256
AUTO_COARSE = 11 / 16

# n_front = 4096 is ~356 000 quarter elements, a dense matrix of ~8 TB: far beyond any run this
# solver is for, and the largest mesh rank 0 still builds in seconds to tens of seconds before the
# memory check (bie_mpi.memory) can refuse it.
MAX_N_FRONT = 4096


def _shell_words(text):
    """The words of a PETSc option string (shell quoting), or None if it does not parse."""
    try:
        return shlex.split(text)
    except ValueError:
        return None

# section -> key -> (default, type, check, allowed-text); one line each.
SCHEMA = {
    "material": {
        "E": (REQUIRED, float, lambda v: v > 0, "a Young's modulus > 0 [Pa]"),
        "nu": (REQUIRED, float, lambda v: -1.0 < v < 0.5, "a Poisson's ratio in (-1, 0.5)"),
        "rho": (REQUIRED, float, lambda v: v > 0, "a density > 0 [kg/m^3]"),
    },
    "crack": {
        "a": (REQUIRED, float, lambda v: v > 0, "the semi-axis along x1 > 0 [m]"),
        "b": (REQUIRED, float, lambda v: v > 0, "the semi-axis along x2, 0 < b <= a [m]"),
    },
    "load": {
        "k2a": (REQUIRED, float, lambda v: 0 <= v <= 50, "shear wave number x a in [0, 50] (0 = static)"),
        "tau": (1.0, float, lambda v: v > 0, "the shear traction amplitude on the faces > 0 [Pa]"),
    },
    "mesh": {
        "n_front": (256, int, lambda v: 16 <= v <= MAX_N_FRONT and v % 4 == 0,
                    f"elements along the whole front: a multiple of 4, 16..{MAX_N_FRONT}"),
        "band_rings": (4, int, lambda v: 2 <= v <= 64, "rings of equal width along the front, 2..64"),
        "front_ratio": (1.0, float, lambda v: 0.1 <= v <= 4.0, "band ring width / front element length, 0.1..4"),
        "front_grading": (1.0, float, lambda v: 0.0 <= v <= 2.0,
                          "exponent α of the curvature grading of the front pieces (length ∝ κ^−α), 0..2"),
        "richardson_n_front": (AUTO, int, lambda v: v == 0 or (16 <= v <= MAX_N_FRONT and v % 4 == 0),
                               "auto, 0 (off) or n_front of a coarser mesh whose SIFs extrapolate the main mesh's: "
                               "a multiple of 4, 16..mesh.n_front − 4"),
    },
    "solver": {
        "symmetry": ("quarter", str, lambda v: v in ("quarter", "full"), "quarter | full"),
        "sif_method": ("tip", str, lambda v: v in ("tip", "sqrt", "front"), "tip | sqrt | front"),
        "sif_rows": (AUTO, int, lambda v: 2 <= v <= 8, "auto or element rows used by the SIF fit, 2..8"),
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

# The contact section when the faces are pressed together and interact by Coulomb friction.
CONTACT = {
    "friction": (REQUIRED, float, lambda v: 0 <= v <= 100, "the friction coefficient k_tau in [0, 100]"),
    "normal_pressure": (REQUIRED, float, lambda v: v > 0, "the constant pressure q_n pressing the faces > 0 [Pa]"),
    "harmonics": (16, int, lambda v: 1 <= v <= 64, "odd harmonics retained (k = 1, 3, ..., 2n-1), 1..64"),
    "tol": (1e-8, float, lambda v: 1e-14 <= v <= 1e-2, "constraint residual max|y - q|/g to stop at, 1e-14..1e-2"),
    "max_iter": (3000, int, lambda v: 1 <= v <= 10 ** 6, "projection iterations at most, 1..1e6"),
    "step": (1.0, float, lambda v: 1e-4 <= v <= 1e4, "Douglas-Rachford step gamma [mu/a per radian], 1e-4..1e4"),
    "min_ppw": (10.0, float, lambda v: 0 <= v <= 100, "elements per wavelength below which a harmonic takes the impedance closure, 0..100"),
    "anderson": (5, int, lambda v: 0 <= v <= 50, "Anderson mixing memory (0 = plain iteration), 0..50"),
    "report_every": (1, int, lambda v: v >= 1, "print the residual every n-th iteration, >= 1"),
}


class CaseError(ValueError):
    """A case that cannot run; str() is the one-line message for the user."""


# The material of the seed's numerical section (§4), as in cases/*.yaml: benchmarks and tests build
# their cases on it.
SEED_MATERIAL = {"E": 200.0e9, "nu": 0.25, "rho": 7800.0}


def auto_coarse(n_front):
    """The coarse n_front that mesh.richardson_n_front = auto gives without contact (0 = one mesh)."""
    return 4 * round(AUTO_COARSE * n_front / 4) if n_front >= AUTO_MIN_N_FRONT else 0


def _resolve_auto(case, as_contact):
    """Replace `auto`: two meshes (coarse auto_coarse) without contact when the coarse mesh admits the
    band (mesh.min_n_front; else one mesh), the tip fit on 2 rows with two meshes and on 4 with one
    (each the most accurate in docs/figures/speed_accuracy.png)."""
    mesh, solver = case["mesh"], case["solver"]
    if mesh["richardson_n_front"] == AUTO:
        coarse = 0 if as_contact else auto_coarse(mesh["n_front"])
        aspect = case["crack"]["b"] / case["crack"]["a"]
        if coarse and coarse < meshmod.min_n_front(aspect, mesh["band_rings"], mesh["front_ratio"]):
            coarse = 0
        mesh["richardson_n_front"] = coarse
    if solver["sif_rows"] == AUTO:
        solver["sif_rows"] = 2 if mesh["richardson_n_front"] else min(4, mesh["band_rings"])


def coarse_case(case):
    """The case of the coarse mesh of mesh.richardson_n_front (None when it is 0)."""
    n_front = case["mesh"]["richardson_n_front"]
    if not n_front:
        return None
    return {**case, "mesh": {**case["mesh"], "n_front": n_front, "richardson_n_front": 0}}


def defaults():
    """The case with every default filled in (REQUIRED keys left out)."""
    out = {}
    for sec, spec in SCHEMA.items():
        if isinstance(spec, dict):
            out[sec] = {k: v[0] for k, v in spec.items() if v[0] is not REQUIRED}
        else:
            out[sec] = spec[0]
    return out


def _short(value, limit=80):
    """repr(value) for a one-line message: at most `limit` characters (a huge int has no repr)."""
    try:
        text = repr(value)
    except ValueError:  # int beyond sys.get_int_max_str_digits()
        return f"<int of {value.bit_length()} bits>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _name(key):
    """A section or key name as given (a non-string YAML key shown by its short repr)."""
    ok = isinstance(key, str) and key.isprintable() and 0 < len(key) <= 80
    return key if ok else _short(key)


def _suggest(name, names):
    if not isinstance(name, str):
        return ""
    close = difflib.get_close_matches(name, list(names), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


def _yaml11_float(path, text, allowed):
    """PyYAML (YAML 1.1) reads `200.0e9` (no exponent sign) as a string: accept such numbers."""
    try:
        return float(text)
    except ValueError:
        raise CaseError(f"{path} = {text!r}: must be float, {allowed}") from None


def _coerce(path, value, typ, check, allowed):
    if typ is type(None):
        if value is not None:
            raise CaseError(f"{path} = {_short(value)}: must be {allowed}")
        return None
    if typ is float and isinstance(value, str):
        value = _yaml11_float(path, value, allowed)
    if typ is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:  # an int beyond the float range
            raise CaseError(f"{path} = {_short(value)}: must be finite, {allowed}") from None
        if not math.isfinite(value):
            raise CaseError(f"{path} = {_short(value)}: must be finite, {allowed}")
    elif typ is int and isinstance(value, int) and not isinstance(value, bool):
        pass
    elif typ is str and isinstance(value, str):
        pass
    else:
        raise CaseError(f"{path} = {_short(value)}: must be {typ.__name__}, {allowed}")
    if not check(value):
        raise CaseError(f"{path} = {_short(value)}: must be {allowed}")
    return value


def validate(raw, as_contact=False):
    """Check a parsed case against SCHEMA; return the resolved case (defaults filled in, `auto`
    replaced). as_contact resolves `auto` as for a contact run although contact is null (the
    no-contact curve of a sweep task that shares the friction runs' factorisations)."""
    if not isinstance(raw, dict):
        raise CaseError(f"case: must be a mapping of sections {sorted(SCHEMA)}, got {type(raw).__name__}")
    case = {}
    for sec in raw:
        if sec not in SCHEMA:
            raise CaseError(f"{_name(sec)}: unknown section{_suggest(sec, SCHEMA)}; allowed: {', '.join(SCHEMA)}")
    for sec, spec in SCHEMA.items():
        given = raw.get(sec)
        if sec == "contact" and given is not None:
            spec = CONTACT
        elif not isinstance(spec, dict):
            value = spec[0] if sec not in raw else given
            case[sec] = _coerce(sec, value, *spec[1:])
            continue
        if given is None:
            given = {}
        if not isinstance(given, dict):
            raise CaseError(f"{sec} = {_short(given)}: must be a mapping with keys {', '.join(spec)}")
        for key in given:
            if key not in spec:
                raise CaseError(f"{sec}.{_name(key)}: unknown key{_suggest(key, spec)}; allowed: {', '.join(spec)}")
        case[sec] = {}
        for key, (default, typ, check, allowed) in spec.items():
            if key not in given:
                if default is REQUIRED:
                    raise CaseError(f"{sec}.{key}: missing; required, {allowed}")
                case[sec][key] = default
            elif default == AUTO and given[key] == AUTO:
                case[sec][key] = AUTO
            else:
                case[sec][key] = _coerce(f"{sec}.{key}", given[key], typ, check, allowed)
    _resolve_auto(case, as_contact or case["contact"] is not None)
    rows, rings = case["solver"]["sif_rows"], case["mesh"]["band_rings"]
    if rows > rings:
        raise CaseError(f"solver.sif_rows = {rows}: must be <= mesh.band_rings = {rings} (the SIF reads band rows)")
    coarse = case["mesh"]["richardson_n_front"]
    if coarse and coarse >= case["mesh"]["n_front"]:
        raise CaseError(f"mesh.richardson_n_front = {coarse}: must be < mesh.n_front = {case['mesh']['n_front']} "
                        f"(the coarser of the two meshes), or 0 (off)")
    if coarse and case["contact"] is not None:
        raise CaseError(f"mesh.richardson_n_front = {coarse}: only for contact: null (friction runs do not "
                        f"converge regularly enough in the mesh to extrapolate); use 0")
    if case["crack"]["b"] > case["crack"]["a"]:
        raise CaseError(f"crack.b = {case['crack']['b']!r}: must be <= crack.a = {case['crack']['a']!r} (a is the major semi-axis)")
    return case


def apply_override(raw, item):
    """Apply one `section.key=value` override (value parsed as YAML) to the raw case dict."""
    if "=" not in item:
        raise CaseError(f"--set {_short(item)}: must be section.key=value")
    path, text = item.split("=", 1)
    parts = path.strip().split(".")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except (yaml.YAMLError, RecursionError):
        raise CaseError(f"--set {_short(item)}: value is not valid YAML") from None
    if len(parts) == 1:
        raw[parts[0]] = value
    elif len(parts) == 2:
        if raw.get(parts[0]) is None:
            raw[parts[0]] = {}
        sec = raw[parts[0]]
        if not isinstance(sec, dict):
            raise CaseError(f"--set {_short(item)}: {_name(parts[0])} is not a section")
        sec[parts[1]] = value
    else:
        raise CaseError(f"--set {_short(item)}: key must be section.key")
    return raw


def load_case(path, overrides=()):
    """Read, override and validate a case file; raise CaseError with a one-line message."""
    if not os.path.isfile(path):
        raise CaseError(f"case file {path!r}: not found")
    try:
        with open(path) as fh:
            raw = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise CaseError(f"case file {path!r}: malformed YAML{where}") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise CaseError(f"case file {path!r}: cannot be read ({why})") from None
    except RecursionError:
        raise CaseError(f"case file {path!r}: nested too deeply") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise CaseError(f"case file {path!r}: must be a mapping of sections, got {type(raw).__name__}")
    for item in overrides:
        apply_override(raw, item)
    return validate(raw)


def dump(case):
    """The resolved case as YAML text (stored in every output file)."""
    return yaml.safe_dump(case, sort_keys=False)
