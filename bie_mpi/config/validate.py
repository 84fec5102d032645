"""Validation of a parsed case against the schema: one-line CaseError naming the key, the value
and what is allowed; defaults filled in and `auto` resolved (the family's mesh, SIF rows).
"""
import difflib
import functools
import math

from ..bem import mesh as meshmod
from ..solvers.closure import closed_orders
from .schema import (AUTO, CONTACT, CONTACT_BAND, EDGE_KS, FAMILY_AUTO, HARMONICS_AUTO, LIFT_MIN_RATIO, LIFT_PPW, MAX_N_FRONT,
                     MESH_HARMONICS, REQUIRED, RETIRED, SCHEMA, STEP_AUTO, WAVELENGTH_N_FRONTS, WAVELENGTH_PPW, CaseError)


def wavelength_n_front(case, top=None):
    """n_front auto of a case whose family has WAVELENGTH_N_FRONTS: the smallest the band admits with
    >= WAVELENGTH_PPW elements per shear wavelength at load.k2a (bem.mesh.Mesh.h) and, with contact,
    top = (k, min_ppw): the highest harmonic below contact.closure_from's edge closure at >= min_ppw, so
    that no harmonic is on the closure for want of elements; else the family's (FAMILY_AUTO), or with
    contact on the contact band's mesh its n_front (CONTACT_BAND). The band (band_rings, front_ratio,
    interior_ratio) and front_grading must be resolved."""
    mesh, k2a = case["mesh"], case["load"]["k2a"]
    aspect = case["crack"]["b"] / case["crack"]["a"]
    lowest = meshmod.min_n_front(aspect, mesh["band_rings"], mesh["front_ratio"])
    for n in WAVELENGTH_N_FRONTS[mesh["element"]]:
        if n < lowest:
            continue
        h = _quarter_h(aspect, n, mesh["band_rings"], mesh["front_ratio"], mesh["front_grading"], mesh["interior_ratio"])
        if _ppw(h, k2a) >= WAVELENGTH_PPW and (top is None or _ppw(h, top[0] * k2a) >= top[1]):
            return n
    band = CONTACT_BAND.get(mesh["element"])
    if top is not None and band and (mesh["band_rings"], mesh["front_ratio"], mesh["interior_ratio"]) == \
            (band["band_rings"], band["front_ratio"], band["interior_ratio"]):
        return band["n_front"]
    return FAMILY_AUTO[mesh["element"]]["n_front"]


@functools.lru_cache(maxsize=1024)
def _quarter_h(aspect, n_front, band_rings, front_ratio, front_grading, interior_ratio):
    """bem.mesh.Mesh.h of the quadrant mesh (the whole crack's is the same): a sweep's validation asks it of
    the same few meshes for each of its cases (jobs/seed_figs.yaml: 1195 mesh builds; `sweep list --count` 10.3 → 1.0 s)."""
    return meshmod.build_quarter(aspect, n_front, band_rings, front_ratio, front_grading, interior_ratio).h


def _ppw(h, k2a):
    """Elements per shear wavelength 2π/(k2a·h) (bem.mesh.Mesh.points_per_wavelength; ∞ when static)."""
    return 2 * math.pi / (k2a * h) if k2a > 0 else math.inf


def _highest_assembled(case, as_contact):
    """(k, min_ppw): the highest harmonic not on the edge closure by order (contact.closure_from, EDGE_KS) of a
    contact case, or of the friction runs a no-contact case shares its mesh with (as_contact: their contact
    section, or True for its defaults)."""
    contact = case["contact"] if case["contact"] is not None else (as_contact if isinstance(as_contact, dict) else {})
    family = FAMILY_AUTO[case["mesh"]["element"]]
    got = {key: contact.get(key) for key in ("harmonics", "min_ppw", "closure_from")}
    for key, typ in (("harmonics", int), ("min_ppw", (int, float)), ("closure_from", int)):
        if not isinstance(got[key], typ) or isinstance(got[key], bool):
            got[key] = AUTO     # unset (or invalid: the friction runs' validation says so)
    harmonics = MESH_HARMONICS if got["harmonics"] == AUTO else min(got["harmonics"], MESH_HARMONICS)
    start = family["closure_from"] if got["closure_from"] == AUTO else got["closure_from"]
    k2a = case["load"]["k2a"]
    top = max([k for k in range(1, 2 * harmonics, 2) if not (start and k >= start and k * k2a >= EDGE_KS)], default=1)
    return top, family["min_ppw"] if got["min_ppw"] == AUTO else got["min_ppw"]


def auto_harmonics(k2a):
    """contact.harmonics auto: HARMONICS_AUTO[0] below k2a HARMONICS_AUTO[1], else HARMONICS_AUTO[2]."""
    return HARMONICS_AUTO[0] if k2a < HARMONICS_AUTO[1] else HARMONICS_AUTO[2]


def _resolve_auto(case, as_contact):
    """Replace `auto`: the mesh and min_ppw of the element family (schema.FAMILY_AUTO), contact.step by k2a
    (schema.STEP_AUTO); the default family's
    n_front by the wavelength (wavelength_n_front: with contact, or as_contact, the mesh on which every
    harmonic below the edge closure by order is assembled if one of WAVELENGTH_N_FRONTS is, else 72, or
    64 on the contact band: schema.CONTACT_BAND, which splits the front ring when band_rings and
    front_ratio are both auto);
    for piecewise constants the tip fit on min(4, band_rings) rows (the most accurate one-mesh fit in
    docs/figures/speed_accuracy.png)."""
    mesh, solver = case["mesh"], case["solver"]
    family = FAMILY_AUTO[mesh["element"]]
    contact = case["contact"] is not None or bool(as_contact)
    adapt = mesh["n_front"] == AUTO and mesh["element"] in WAVELENGTH_N_FRONTS
    band = CONTACT_BAND.get(mesh["element"]) if contact else None
    if band and mesh["band_rings"] == AUTO and mesh["front_ratio"] == AUTO:
        mesh["band_rings"], mesh["front_ratio"] = band["band_rings"], band["front_ratio"]
        if mesh["interior_ratio"] == AUTO:
            mesh["interior_ratio"] = band["interior_ratio"]
    for key in ("n_front", "band_rings", "front_ratio", "front_grading"):
        if mesh[key] == AUTO:
            mesh[key] = family[key]
    if mesh["interior_ratio"] == AUTO:
        mesh["interior_ratio"] = mesh["front_ratio"]    # the interior at the ring width, as before the key
    if adapt:
        mesh["n_front"] = wavelength_n_front(case, _highest_assembled(case, as_contact) if contact else None)
    if case["contact"] is not None:
        for key in ("min_ppw", "closure_from"):
            if case["contact"][key] == AUTO:
                case["contact"][key] = family[key]
        if case["contact"]["harmonics"] == AUTO:
            case["contact"]["harmonics"] = auto_harmonics(case["load"]["k2a"])
        if case["contact"]["step"] == AUTO:
            case["contact"]["step"] = STEP_AUTO[0] + STEP_AUTO[1] * case["load"]["k2a"]
    if mesh["element"] != "constant":
        # the √-weighted families read the SIFs from φ at the front (results.sif.FrontValues): no fit over rows
        solver["sif_rows"] = 0 if solver["sif_rows"] == AUTO else solver["sif_rows"]
    if solver["sif_rows"] == AUTO:
        solver["sif_rows"] = min(4, mesh["band_rings"])


# contact.error_estimate: refine refines the mesh by this factor in n_front (app.estimate).
REFINE_FACTOR = 4.0 / 3.0
# The version of contact.error_estimate: refine that a task file's bars were made by (attribute
# error_estimate_version; absent: 1). 1 stepped the mesh at the run's K harmonics, 2 at 2K (refined_case),
# 3 splits that step into the elements' (the run's closure held) and the closure's, each counted (app.estimate).
# A sweep task whose bars an earlier version made is stale (app.sweep.status): same case, other bars.
ESTIMATE_VERSION = 3


def refined_n_front(n_front, factor=REFINE_FACTOR):
    """n_front × factor, rounded up to the multiple of 4 a quarter mesh needs (config.schema)."""
    return 4 * int(math.ceil(n_front * factor / 4 - 1e-9))


def lift_n_front(case, k):
    """n_front of the finer mesh of contact.lift (app.lift): the smallest multiple of 4, at least LIFT_MIN_RATIO × the
    case's, with >= LIFT_PPW elements per shear wavelength at order k (the case's band keys; CaseError beyond
    MAX_N_FRONT)."""
    mesh, k2a = case["mesh"], case["load"]["k2a"]
    keys = (case["crack"]["b"] / case["crack"]["a"], mesh["band_rings"], mesh["front_ratio"], mesh["front_grading"],
            mesh["interior_ratio"])
    h = _quarter_h(keys[0], mesh["n_front"], *keys[1:])
    n = max(refined_n_front(mesh["n_front"], LIFT_MIN_RATIO),
            4 * int(math.ceil(mesh["n_front"] * LIFT_PPW / _ppw(h, k * k2a) / 4)))
    while n <= MAX_N_FRONT and _ppw(_quarter_h(keys[0], n, *keys[1:]), k * k2a) < LIFT_PPW:
        n += 4
    if n > MAX_N_FRONT:
        raise CaseError(f"contact.lift = {case['contact']['lift']}: harmonic k = {k} at k2a {k2a:g} needs "
                        f"n_front > {MAX_N_FRONT} for {LIFT_PPW:g} elements per wavelength; lift fewer orders")
    return n


def lift_case(case, k):
    """The case of contact.lift's finer mesh for lifted orders up to k: n_front by lift_n_front, nothing lifted."""
    return {**case, "mesh": {**case["mesh"], "n_front": lift_n_front(case, k)}, "contact": {**case["contact"], "lift": 0}}


def refined_closure_from(closure_from, times=1):
    """contact.closure_from refined: each time the order from which the edge closure serves by order is about
    doubled (2k − 1: 13 → 25 → 49); 0 (never) stays 0."""
    for _ in range(times):
        closure_from = 2 * closure_from - 1 if closure_from else 0
    return closure_from


def refined_case(case):
    """The resolved case with n_front × REFINE_FACTOR and, with contact, closure_from refined (refined_closure_from)
    on the doubled harmonics (doubled_harmonics): the mesh-and-closure knob of contact.error_estimate: refine,
    stepped from the harmonics knob's refined level so that the two steps add up to the run refined in both."""
    out = {**case, "mesh": {**case["mesh"], "n_front": refined_n_front(case["mesh"]["n_front"])}}
    if case["contact"] is not None:
        out["contact"] = {**doubled_harmonics(case)["contact"],
                          "closure_from": refined_closure_from(case["contact"]["closure_from"])}
    return out


def doubled_harmonics(case):
    """The contact case with 2K odd harmonics: the harmonics knob of contact.error_estimate: refine (app.estimate;
    the memory and sweep-time models count it too)."""
    return {**case, "contact": {**case["contact"], "harmonics": 2 * case["contact"]["harmonics"]}}


def short_repr(value, limit=80):
    """repr(value) for a one-line message: at most `limit` characters (a huge int has no repr)."""
    try:
        text = repr(value)
    except ValueError:  # int beyond sys.get_int_max_str_digits()
        return f"<int of {value.bit_length()} bits>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def key_name(key):
    """A section or key name as given (a non-string YAML key shown by its short repr)."""
    ok = isinstance(key, str) and key.isprintable() and 0 < len(key) <= 80
    return key if ok else short_repr(key)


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
            raise CaseError(f"{path} = {short_repr(value)}: must be {allowed}")
        return None
    if typ is float and isinstance(value, str):
        value = _yaml11_float(path, value, allowed)
    if typ is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:  # an int beyond the float range
            raise CaseError(f"{path} = {short_repr(value)}: must be finite, {allowed}") from None
        if not math.isfinite(value):
            raise CaseError(f"{path} = {short_repr(value)}: must be finite, {allowed}")
    elif typ is int and isinstance(value, int) and not isinstance(value, bool):
        pass
    elif typ is str and isinstance(value, str):
        pass
    else:
        raise CaseError(f"{path} = {short_repr(value)}: must be {typ.__name__}, {allowed}")
    if not check(value):
        raise CaseError(f"{path} = {short_repr(value)}: must be {allowed}")
    return value


def validate(raw, as_contact=False):
    """Check a parsed case against SCHEMA; return the resolved case (defaults filled in, `auto`
    replaced). as_contact resolves `auto` as for a contact run although contact is null (the
    no-contact curve of a sweep task that shares the friction runs' factorisations): True, or the
    friction runs' contact section (its harmonics and min_ppw choose the mesh)."""
    if not isinstance(raw, dict):
        raise CaseError(f"case: must be a mapping of sections {sorted(SCHEMA)}, got {type(raw).__name__}")
    case = {}
    for sec in raw:
        if sec not in SCHEMA:
            raise CaseError(f"{key_name(sec)}: unknown section{_suggest(sec, SCHEMA)}; allowed: {', '.join(SCHEMA)}")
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
            raise CaseError(f"{sec} = {short_repr(given)}: must be a mapping with keys {', '.join(spec)}")
        for key in given:
            if (sec, key) in RETIRED:
                raise CaseError(f"{sec}.{key}: {RETIRED[sec, key]}")
            if key not in spec:
                raise CaseError(f"{sec}.{key_name(key)}: unknown key{_suggest(key, spec)}; allowed: {', '.join(spec)}")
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
    if case["crack"]["b"] > case["crack"]["a"]:
        raise CaseError(f"crack.b = {case['crack']['b']!r}: must be <= crack.a = {case['crack']['a']!r} (a is the major semi-axis)")
    _resolve_auto(case, as_contact)
    rows, rings = case["solver"]["sif_rows"], case["mesh"]["band_rings"]
    element = case["mesh"]["element"]
    if element != "constant" and rows:
        raise CaseError(f"solver.sif_rows = {rows}: only for mesh.element = constant "
                        f"(mesh.element = {element} reads the SIFs from φ at the front); use auto")
    if element == "constant" and rows == 0:
        raise CaseError("solver.sif_rows = 0: mesh.element = constant needs 2..8 rows for its SIF fit (or auto)")
    if element == "constant" and rings < 2:
        raise CaseError(f"mesh.band_rings = {rings}: must be >= 2 for mesh.element = constant (the SIF fit reads 2 rows)")
    if rows > rings:
        raise CaseError(f"solver.sif_rows = {rows}: must be <= mesh.band_rings = {rings} (the SIF reads band rows)")
    if element == "constant" and case["contact"] is not None and case["contact"]["lift"]:
        raise CaseError(f"contact.lift = {case['contact']['lift']}: only for mesh.element = sqrt_quadratic or "
                        "sqrt_constant (piecewise constants' closure has no edge to lift); use 0")
    if case["contact"] is not None and case["contact"]["lift"] and lifted_orders(case):
        lift_n_front(case, max(lifted_orders(case)))        # the finer mesh must exist: CaseError now, not mid-run
    return case


def lifted_orders(case):
    """The orders contact.lift lifts: the lowest contact.lift of the case's odd harmonics that the mesh puts on the
    closure (solvers.closure.closed_orders, from the mesh's h); [] without contact.lift."""
    if case["contact"] is None or not case["contact"]["lift"]:
        return []
    c, mesh, k2a = case["contact"], case["mesh"], case["load"]["k2a"]
    h = _quarter_h(case["crack"]["b"] / case["crack"]["a"], mesh["n_front"], mesh["band_rings"], mesh["front_ratio"],
                   mesh["front_grading"], mesh["interior_ratio"])
    closed = closed_orders(lambda k_s: _ppw(h, k_s), k2a, range(1, 2 * c["harmonics"], 2), c["min_ppw"],
                           c["closure_from"], EDGE_KS)
    return closed[:c["lift"]]
