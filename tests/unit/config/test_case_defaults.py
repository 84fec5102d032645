"""Tests of bie_mpi.config: schema defaults and the resolution of `auto` (the family's mesh, sif_rows)."""
import copy

import pytest

from bie_mpi.config import SCHEMA, defaults, validate
from raw_case import err, minimal


# --- defaults ----------------------------------------------------------------------------------

def test_defaults_filled_in():
    case = validate(minimal())
    assert case["load"]["tau"] == 1.0
    # a case that names no element family keeps the first version's family: piecewise constants, and for
    # them auto is one mesh of n_front 256 with the tip fit on 4 rows
    assert case["mesh"] == {"element": "constant", "n_front": 256, "band_rings": 4, "front_ratio": 1.0,
                            "interior_ratio": 1.0, "front_grading": 1.0}
    assert case["solver"] == {"symmetry": "quarter", "sif_method": "tip", "sif_rows": 4,
                              "kernel": "hybrid", "near_factor": 3.0}
    assert case["petsc_options"] == ""
    assert case["output"] == {"path": "results/out.h5"}
    assert case["contact"] is None
    # every SCHEMA section/key is present in the resolved case, nothing else
    assert set(case) == set(SCHEMA)
    for sec, spec in SCHEMA.items():
        if isinstance(spec, dict):
            assert set(case[sec]) == set(spec)


def test_sif_rows_auto_and_explicit_values_win():
    raw = minimal()
    assert validate(raw)["solver"]["sif_rows"] == 4
    assert validate(raw, as_contact=True)["solver"]["sif_rows"] == 4
    raw["solver"] = {"sif_rows": 3}
    assert validate(raw)["solver"]["sif_rows"] == 3
    raw["mesh"], raw["solver"] = {"band_rings": 3}, {}
    assert validate(raw)["solver"]["sif_rows"] == 3       # auto never asks for more rows than the band has


@pytest.mark.parametrize("value", [0, 176, "auto"])
def test_the_two_mesh_key_is_refused_as_retired(value):
    """mesh.richardson_n_front (the first version's two-mesh extrapolation) is gone: any value is refused
    with one line that says why and what to do."""
    raw = minimal()
    raw["mesh"] = {"richardson_n_front": value}
    msg = err(raw)
    assert msg.startswith("mesh.richardson_n_front: retired with the two-mesh extrapolation") and "remove the key" in msg


@pytest.mark.parametrize("key,value", [("solver.sif_rows", "two"),
                                       ("mesh.n_front", "Auto"), ("contact.max_iter", "auto")])
def test_auto_only_where_allowed(key, value):
    raw = minimal()
    sec, k = key.split(".")
    if sec == "contact":
        raw["contact"] = {"friction": 0.3, "normal_pressure": 1.0}
    raw.setdefault(sec, {})[k] = value
    msg = err(raw)
    assert msg.startswith(f"{key} = {value!r}: must be int, ")
    assert msg.split(": must be int, ")[1].startswith("auto") == (key != "contact.max_iter")


@pytest.mark.parametrize("element, want", [
    ("constant", {"n_front": 256, "band_rings": 4, "front_grading": 1.0, "min_ppw": 10.0, "closure_from": 0}),
    ("sqrt_quadratic", {"n_front": 64, "band_rings": 2, "front_grading": 0.0, "min_ppw": 2.0, "closure_from": 0}),
    ("sqrt_constant", {"n_front": 128, "band_rings": 1, "front_grading": 0.0, "min_ppw": 55.0, "closure_from": 0})])
def test_auto_follows_the_element_family(element, want):
    """mesh.n_front, band_rings, front_grading and contact.min_ppw `auto` are the family's (FAMILY_AUTO), but
    with contact sqrt_quadratic takes the contact band (CONTACT_BAND: the front ring split, 64 where no smaller
    mesh assembles every harmonic); the √-weighted families read K from φ at the front: no rows, one mesh."""
    raw = minimal()
    raw["mesh"] = {"element": element}
    raw["load"]["k2a"] = 5.0                  # the default family's n_front with contact: its 72 from k2a 4 up
    raw["contact"] = {"friction": 0.3, "normal_pressure": 1.0}
    case = validate(raw)
    got = {k: case["mesh"][k] for k in ("n_front", "band_rings", "front_grading")}
    assert {**got, "min_ppw": case["contact"]["min_ppw"], "closure_from": case["contact"]["closure_from"]} == want
    if element != "constant":
        assert case["solver"]["sif_rows"] == 0


@pytest.mark.parametrize("b, k2a, want", [(1.0, 0.0, 40), (1.0, 1.0, 40), (1.0, 3.0, 48), (1.0, 4.5, 64),
                                          (1.0, 6.0, 72), (0.5, 1.0, 48), (0.5, 5.0, 56), (0.5, 6.0, 72)])
def test_sqrt_quadratic_n_front_auto_follows_the_wavelength_without_contact(b, k2a, want):
    """No contact: the smallest of WAVELENGTH_N_FRONTS the band admits (a/b = 2: 48) with >= 12 elements
    per shear wavelength at k2a, else the family's 72; given n_front and contact keep theirs."""
    from bie_mpi.bem import mesh as meshmod
    from bie_mpi.config.schema import WAVELENGTH_PPW
    raw = minimal()
    raw["crack"]["b"], raw["load"]["k2a"], raw["mesh"] = b, k2a, {"element": "sqrt_quadratic"}
    case = validate(copy.deepcopy(raw))
    assert case["mesh"]["n_front"] == want
    if want < 72:
        assert meshmod.build(case).points_per_wavelength(k2a) >= WAVELENGTH_PPW
    assert validate({**copy.deepcopy(raw), "mesh": {"element": "sqrt_quadratic", "n_front": 96}})["mesh"]["n_front"] == 96


@pytest.mark.parametrize("b, k2a, harmonics, closure_from, want", [
    (1.0, 0.0, 16, 0, 40), (1.0, 0.5, 16, 0, 40), (1.0, 0.6, 16, 0, 48), (1.0, 0.7, 16, 0, 56), (1.0, 1.0, 16, 0, None),
    (1.0, 1.0, 8, 0, 40), (1.0, 1.5, 8, 0, 56), (0.5, 0.5, 16, 0, 48), (0.5, 1.0, 16, 0, 64), (0.5, 3.0, 16, 0, None),
    (1.0, 1.0, 16, 13, 40), (1.0, 2.0, 16, 13, 56), (1.0, 3.0, 16, 13, None)])
def test_sqrt_quadratic_n_front_auto_with_contact_assembles_every_harmonic(b, k2a, harmonics, closure_from, want):
    """With contact: the smallest of WAVELENGTH_N_FRONTS on which the highest harmonic (below the edge closure
    by order when contact.closure_from is set: k < closure_from or k·k2a < EDGE_KS) has >= min_ppw elements
    per wavelength (none on the closure for want of elements; the mesh then moves R by < 1e-4: README,
    "Frictional contact"), else (want None) the contact band's 64 on the split front ring; a no-contact curve
    on the friction runs' factorisations gets the same."""
    from bie_mpi.bem import mesh as meshmod
    from bie_mpi.config.schema import CONTACT_BAND, EDGE_KS, FAMILY_AUTO
    fallback = want is None
    want = CONTACT_BAND["sqrt_quadratic"]["n_front"] if fallback else want
    raw = minimal()
    raw["crack"]["b"], raw["load"]["k2a"], raw["mesh"] = b, k2a, {"element": "sqrt_quadratic"}
    contact = {"friction": 0.3, "normal_pressure": 1.0, "harmonics": harmonics}
    if closure_from:
        contact["closure_from"] = closure_from
    case = validate({**copy.deepcopy(raw), "contact": contact})
    assert case["mesh"]["n_front"] == want
    if not fallback:
        top = max(k for k in range(1, 2 * harmonics, 2) if not closure_from or k < closure_from or k * k2a < EDGE_KS)
        ppw = meshmod.build(case).points_per_wavelength(top * k2a)
        assert ppw >= FAMILY_AUTO["sqrt_quadratic"]["min_ppw"] == case["contact"]["min_ppw"]
        assert case["contact"]["closure_from"] == (closure_from or FAMILY_AUTO["sqrt_quadratic"]["closure_from"])
    assert validate(copy.deepcopy(raw), as_contact=contact)["mesh"]["n_front"] == want


@pytest.mark.parametrize("mesh, solver, start", [
    ({"element": "sqrt_quadratic"}, {"sif_rows": 2}, "solver.sif_rows = 2: only for mesh.element = constant"),
    ({"element": "constant", "band_rings": 1}, {}, "mesh.band_rings = 1: must be >= 2 for mesh.element = constant"),
    ({"element": "constant"}, {"sif_rows": 0}, "solver.sif_rows = 0: mesh.element = constant needs 2..8 rows"),
    ({"element": "linear"}, {}, "mesh.element = 'linear': must be sqrt_quadratic | sqrt_constant | constant")])
def test_family_settings_refused(mesh, solver, start):
    raw = minimal()
    raw["mesh"], raw["solver"] = mesh, solver
    assert err(raw).startswith(start)


def test_defaults_function_leaves_out_required():
    d = defaults()
    assert "E" not in d["material"] and "k2a" not in d["load"]
    assert d["load"] == {"tau": 1.0}
    assert d["mesh"]["n_front"] == "auto" and d["mesh"]["element"] == "constant"


def test_validate_does_not_mutate_input():
    raw = minimal()
    before = copy.deepcopy(raw)
    validate(raw)
    assert raw == before


def test_int_accepted_for_float_and_converted():
    raw = minimal()
    raw["material"]["E"] = 200_000_000_000
    raw["crack"] = {"a": 2, "b": 1}
    case = validate(raw)
    assert isinstance(case["material"]["E"], float) and case["material"]["E"] == 2e11
    assert isinstance(case["crack"]["a"], float)


def test_b_above_a_is_refused_before_the_wavelength_rule_builds_a_mesh():
    """crack.b > crack.a: the one-line CaseError, not the mesh builder's error from resolving n_front auto."""
    raw = minimal()
    raw["crack"], raw["mesh"] = {"a": 0.5, "b": 1.0}, {"element": "sqrt_quadratic"}
    assert err(raw) == "crack.b = 1.0: must be <= crack.a = 0.5 (a is the major semi-axis)"


@pytest.mark.parametrize("b, k2a, want", [(1.0, 0.0, 16), (1.0, 0.7, 16), (1.0, 0.8, 64), (0.5, 3.0, 64), (1.0, 6.0, 64)])
def test_contact_harmonics_auto_follows_k2a_and_keeps_the_mesh(b, k2a, want):
    """contact.harmonics auto: 16 below k2a 0.8 (every bar within 0.5 % there), 64 from it (schema.HARMONICS_AUTO:
    R within 0.11 % of 128 harmonics); the mesh n_front auto picks is that of 16 harmonics (schema.MESH_HARMONICS),
    so the extra harmonics go on the closure; an explicit number is kept."""
    raw = minimal()
    raw["crack"]["b"], raw["load"]["k2a"], raw["mesh"] = b, k2a, {"element": "sqrt_quadratic"}
    contact = {"friction": 0.3, "normal_pressure": 1.0}
    case = validate({**copy.deepcopy(raw), "contact": contact})
    assert case["contact"]["harmonics"] == want
    sixteen = validate({**copy.deepcopy(raw), "contact": {**contact, "harmonics": 16}})
    assert sixteen["contact"]["harmonics"] == 16 and sixteen["mesh"] == case["mesh"]
    assert validate({**copy.deepcopy(raw), "contact": {**contact, "harmonics": "auto"}}) == case


def test_contact_harmonics_range_is_named():
    raw = minimal()
    raw["contact"] = {"friction": 0.3, "normal_pressure": 1.0, "harmonics": 257}
    assert err(raw).startswith("contact.harmonics = 257: must be auto (16 below k2a 0.8, else 64) or the odd harmonics")


@pytest.mark.parametrize("mesh, contact, want", [
    ({}, False, (1, 1.0, 1.0)),
    ({}, True, (2, 0.5, 1.0)),                               # the contact band: the front ring split
    ({"front_ratio": 0.5}, True, (1, 0.5, 0.5)),             # interior_ratio auto: the ring width, as before the key
    ({"band_rings": 1}, True, (1, 1.0, 1.0)),                # a named band key: no contact band
    ({"front_ratio": 1.0, "interior_ratio": 2.0}, True, (1, 1.0, 2.0)),
    ({"band_rings": 2, "front_ratio": 0.5, "interior_ratio": 1.0}, False, (2, 0.5, 1.0))])   # the split, named
def test_interior_ratio_auto_is_the_ring_width(mesh, contact, want):
    """mesh.interior_ratio auto keeps the interior at the band's ring width (what a case file meant before the key);
    named, it sets the interior apart from the rings. With contact and band_rings and front_ratio both auto,
    sqrt_quadratic takes the contact band (schema.CONTACT_BAND)."""
    raw = minimal()
    raw["mesh"] = {"element": "sqrt_quadratic", "n_front": 72, **mesh}
    if contact:
        raw["contact"] = {"friction": 0.3, "normal_pressure": 1.0}
    m = validate(raw)["mesh"]
    assert (m["band_rings"], m["front_ratio"], m["interior_ratio"]) == want
