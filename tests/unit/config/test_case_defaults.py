"""Tests of bie_mpi.config: schema defaults, validation messages, --set overrides, YAML loading, dump round trip."""
import copy
import math

import pytest
import yaml

from bie_mpi import config as casemod
from bie_mpi.config import CaseError, SCHEMA, apply_override, defaults, dump, load_case, validate

# Exact-equality round trips need no tolerance; floats compared after a YAML round trip use this
# (repr-based float dumping in PyYAML is exact, so any nonzero error would be a real loss).
FLOAT_ROUND_TRIP_TOL = 0.0


def minimal():
    """The smallest raw case that validates: the REQUIRED keys only."""
    return {
        "material": {"E": 200.0e9, "nu": 0.25, "rho": 7800.0},
        "crack": {"a": 1.0, "b": 0.5},
        "load": {"k2a": 1.0},
    }


def err(raw):
    with pytest.raises(CaseError) as info:
        validate(raw)
    msg = str(info.value)
    assert "\n" not in msg, "CaseError messages must be one line"
    return msg


# --- defaults ----------------------------------------------------------------------------------

def test_defaults_filled_in():
    case = validate(minimal())
    assert case["load"]["tau"] == 1.0
    # no contact, n_front 256: the two-mesh default (richardson_n_front auto = 176, tip fit on 2 rows)
    assert case["mesh"] == {"n_front": 256, "band_rings": 4, "front_ratio": 1.0, "front_grading": 1.0,
                            "richardson_n_front": 176}
    assert case["solver"] == {"symmetry": "quarter", "sif_method": "tip", "sif_rows": 2,
                              "kernel": "hybrid", "near_factor": 3.0}
    assert case["petsc_options"] == ""
    assert case["output"] == {"path": "results/out.h5"}
    assert case["contact"] is None
    # every SCHEMA section/key is present in the resolved case, nothing else
    assert set(case) == set(SCHEMA)
    for sec, spec in SCHEMA.items():
        if isinstance(spec, dict):
            assert set(case[sec]) == set(spec)


@pytest.mark.parametrize("n_front,contact,coarse,rows", [
    (256, None, 176, 2), (384, None, 264, 2), (512, None, 352, 2),   # 11/16 of n_front, multiple of 4
    (252, None, 0, 4), (176, None, 0, 4), (64, None, 0, 4),          # below 256: one mesh
    (256, {"friction": 0.3, "normal_pressure": 1.0}, 0, 4),          # friction: one mesh
])
def test_auto_resolution(n_front, contact, coarse, rows):
    raw = minimal()
    raw["mesh"] = {"n_front": n_front, "richardson_n_front": "auto"}
    raw["solver"] = {"sif_rows": "auto"}
    raw["contact"] = contact
    case = validate(raw)
    assert (case["mesh"]["richardson_n_front"], case["solver"]["sif_rows"]) == (coarse, rows)


def test_auto_one_mesh_where_the_coarse_mesh_cannot_hold_the_band():
    """a/b = 2.5 at n_front 256: 176 is below mesh.min_n_front (256), so auto keeps one mesh, and the
    mesh builds (the two-mesh default would stop at the coarse mesh's band check)."""
    from bie_mpi.bem import mesh as meshmod
    raw = minimal()
    raw["crack"] = {"a": 1.0, "b": 0.4}
    assert meshmod.min_n_front(0.4, 4, 1.0) == 256
    case = validate(raw)
    assert (case["mesh"]["richardson_n_front"], case["solver"]["sif_rows"]) == (0, 4)
    assert meshmod.build(case).n > 0
    raw["crack"] = {"a": 1.0, "b": 0.5}                     # a/b = 2: 176 is exactly the smallest
    assert meshmod.min_n_front(0.5, 4, 1.0) == 176 and validate(raw)["mesh"]["richardson_n_front"] == 176


def test_auto_as_contact_and_explicit_values_win():
    raw = minimal()
    case = validate(raw, as_contact=True)       # a sweep's no-contact curve on friction factorisations
    assert case["mesh"]["richardson_n_front"] == 0 and case["solver"]["sif_rows"] == 4
    raw["mesh"] = {"richardson_n_front": 0}
    assert validate(raw)["solver"]["sif_rows"] == 4       # one mesh: 4 rows
    raw["mesh"] = {"richardson_n_front": 128}
    raw["solver"] = {"sif_rows": 3}
    case = validate(raw)
    assert case["mesh"]["richardson_n_front"] == 128 and case["solver"]["sif_rows"] == 3
    raw["mesh"] = {"band_rings": 3, "richardson_n_front": 0}
    raw["solver"] = {}
    assert validate(raw)["solver"]["sif_rows"] == 3       # auto never asks for more rows than the band has


@pytest.mark.parametrize("key,value", [("mesh.richardson_n_front", "Auto"), ("solver.sif_rows", "two"),
                                       ("mesh.n_front", "auto")])
def test_auto_only_where_allowed(key, value):
    raw = minimal()
    sec, k = key.split(".")
    raw.setdefault(sec, {})[k] = value
    msg = err(raw)
    assert msg.startswith(f"{key} = {value!r}: must be int, ")
    assert msg.split(": must be int, ")[1].startswith("auto") == (key != "mesh.n_front")


def test_defaults_function_leaves_out_required():
    d = defaults()
    assert "E" not in d["material"] and "k2a" not in d["load"]
    assert d["load"] == {"tau": 1.0}
    assert d["mesh"]["n_front"] == 256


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


# --- required keys -----------------------------------------------------------------------------

@pytest.mark.parametrize("sec,key", [("material", "E"), ("material", "nu"), ("material", "rho"),
                                     ("crack", "a"), ("crack", "b"), ("load", "k2a")])
def test_missing_required_key_named(sec, key):
    raw = minimal()
    del raw[sec][key]
    msg = err(raw)
    assert msg.startswith(f"{sec}.{key}: missing")


def test_missing_section_names_first_required_key():
    raw = minimal()
    del raw["material"]
    assert err(raw).startswith("material.E: missing")


def test_empty_case_is_missing_material_E():
    assert err({}).startswith("material.E: missing")


def test_non_mapping_case():
    assert "must be a mapping" in err([1, 2])


# --- unknown keys ------------------------------------------------------------------------------

def test_unknown_key_suggests_nearest():
    raw = minimal()
    raw["mesh"] = {"nfront": 64}
    msg = err(raw)
    assert msg.startswith("mesh.nfront: unknown key")
    assert "did you mean n_front" in msg


def test_unknown_section_suggests_nearest():
    raw = minimal()
    raw["solvr"] = {}
    msg = err(raw)
    assert msg.startswith("solvr: unknown section")
    assert "did you mean solver" in msg


def test_unknown_key_without_close_match_lists_allowed():
    raw = minimal()
    raw["load"]["zzzz"] = 1
    msg = err(raw)
    assert "did you mean" not in msg
    assert "allowed: k2a, tau" in msg


# --- types -------------------------------------------------------------------------------------

@pytest.mark.parametrize("sec,key,value,typ", [
    ("crack", "a", "big", "float"),            # str for float
    ("material", "E", True, "float"),          # bool for float
    ("material", "E", [1.0], "float"),         # list for float
    ("mesh", "n_front", True, "int"),          # bool for int
    ("mesh", "n_front", 64.0, "int"),          # float for int
    ("mesh", "n_front", "64", "int"),          # str for int
    ("solver", "symmetry", 1, "str"),          # int for str
])
def test_wrong_type(sec, key, value, typ):
    raw = minimal()
    raw.setdefault(sec, {})[key] = value
    msg = err(raw)
    assert msg.startswith(f"{sec}.{key} = {value!r}: must be {typ}")


def test_contact_null_or_absent_is_none():
    raw = minimal()
    assert validate(raw)["contact"] is None
    raw["contact"] = None
    assert validate(raw)["contact"] is None


def test_contact_not_a_mapping():
    raw = minimal()
    raw["contact"] = 3
    assert err(raw).startswith("contact = 3: must be")


# --- ranges ------------------------------------------------------------------------------------

@pytest.mark.parametrize("nu", [0.5, 0.7, -1.0, -1.5])
def test_poisson_ratio_out_of_range(nu):
    raw = minimal()
    raw["material"]["nu"] = nu
    msg = err(raw)
    assert msg.startswith(f"material.nu = {float(nu)!r}")
    assert "(-1, 0.5)" in msg


@pytest.mark.parametrize("nu", [-0.999, 0.0, 0.499])
def test_poisson_ratio_in_range(nu):
    raw = minimal()
    raw["material"]["nu"] = nu
    assert validate(raw)["material"]["nu"] == nu


def test_b_greater_than_a():
    raw = minimal()
    raw["crack"] = {"a": 1.0, "b": 1.5}
    msg = err(raw)
    assert msg.startswith("crack.b = 1.5")
    assert "crack.a" in msg


def test_b_equal_a_allowed():
    raw = minimal()
    raw["crack"] = {"a": 1.0, "b": 1.0}
    assert validate(raw)["crack"]["b"] == 1.0


def test_negative_k2a():
    raw = minimal()
    raw["load"]["k2a"] = -0.5
    assert err(raw).startswith("load.k2a = -0.5: must be")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "nan", "inf"])
def test_non_finite_rejected(value):
    raw = minimal()
    raw["material"]["E"] = value
    msg = err(raw)
    assert msg.startswith("material.E = ")
    assert "finite" in msg


@pytest.mark.parametrize("sec,key,value", [
    ("mesh", "n_front", 66),          # not a multiple of 4
    ("mesh", "n_front", 12),          # < 16
    ("mesh", "band_rings", 1),
    ("mesh", "front_ratio", 5.0),
    ("mesh", "front_grading", -0.5),
    ("solver", "symmetry", "half"),
    ("solver", "sif_method", "fit"),
    ("solver", "sif_rows", 9),
    ("solver", "kernel", "exact"),
    ("output", "path", "out.txt"),
    ("material", "rho", 0.0),
    ("load", "tau", -1.0),
])
def test_other_ranges(sec, key, value):
    raw = minimal()
    raw.setdefault(sec, {})[key] = value
    assert err(raw).startswith(f"{sec}.{key} = ")


# --- --set overrides ---------------------------------------------------------------------------

def test_apply_override_parses_yaml_values():
    raw = minimal()
    apply_override(raw, "mesh.n_front=128")
    apply_override(raw, "solver.symmetry=full")
    apply_override(raw, "load.k2a=2.5")
    apply_override(raw, "petsc_options=-ksp_view")
    case = validate(raw)
    assert case["mesh"]["n_front"] == 128 and isinstance(case["mesh"]["n_front"], int)
    assert case["solver"]["symmetry"] == "full"
    assert case["load"]["k2a"] == 2.5
    assert case["petsc_options"] == "-ksp_view"


def test_apply_override_value_with_equals_sign():
    raw = minimal()
    apply_override(raw, "petsc_options=-bie_mat_type=aij")
    assert raw["petsc_options"] == "-bie_mat_type=aij"


def test_apply_override_replaces_file_value():
    raw = minimal()
    apply_override(raw, "crack.b=0.25")
    assert validate(raw)["crack"]["b"] == 0.25


@pytest.mark.parametrize("item,fragment", [
    ("mesh.n_front", "must be section.key=value"),   # no '='
    ("a.b.c=1", "key must be section.key"),            # too deep
    ("mesh.n_front=[1,", "not valid YAML"),            # bad YAML value
])
def test_apply_override_bad(item, fragment):
    with pytest.raises(CaseError) as info:
        apply_override(minimal(), item)
    assert fragment in str(info.value)
    assert repr(item) in str(info.value)


def test_apply_override_into_non_section():
    raw = minimal()
    raw["petsc_options"] = "x"
    with pytest.raises(CaseError, match="is not a section"):
        apply_override(raw, "petsc_options.x=1")


def test_override_bad_value_caught_by_validation():
    raw = minimal()
    apply_override(raw, "mesh.n_front=abc")
    assert err(raw).startswith("mesh.n_front = 'abc': must be int")


# --- YAML files --------------------------------------------------------------------------------

def test_yaml11_float_accepted(tmp_path):
    # PyYAML reads 200.0e9 (no exponent sign) as the *string* '200.0e9'
    assert yaml.safe_load("E: 200.0e9")["E"] == "200.0e9"
    p = tmp_path / "c.yaml"
    p.write_text("material: {E: 200.0e9, nu: 0.25, rho: 7.8e3}\ncrack: {a: 1.0, b: 1.0}\nload: {k2a: 1e0}\n")
    case = load_case(str(p))
    assert case["material"]["E"] == 200.0e9 and isinstance(case["material"]["E"], float)
    assert case["material"]["rho"] == 7800.0
    assert case["load"]["k2a"] == 1.0


def test_load_case_with_overrides(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(minimal()))
    case = load_case(str(p), ["mesh.n_front=64", "load.k2a=0"])
    assert case["mesh"]["n_front"] == 64 and case["load"]["k2a"] == 0.0


def test_malformed_yaml(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("material: {E: 1.0, nu: 0.25\ncrack: [\n")
    with pytest.raises(CaseError) as info:
        load_case(str(p))
    msg = str(info.value)
    assert "malformed YAML" in msg and str(p) in msg and "line" in msg
    assert "\n" not in msg


def test_missing_file(tmp_path):
    p = tmp_path / "nope.yaml"
    with pytest.raises(CaseError) as info:
        load_case(str(p))
    assert str(info.value) == f"case file {str(p)!r}: not found"


def test_empty_file_reports_missing_key(tmp_path):
    p = tmp_path / "empty.yaml"
    p.write_text("")
    with pytest.raises(CaseError, match=r"^material\.E: missing"):
        load_case(str(p))


def test_yaml_not_a_mapping(tmp_path):
    p = tmp_path / "list.yaml"
    p.write_text("- 1\n- 2\n")
    with pytest.raises(CaseError, match="must be a mapping"):
        load_case(str(p))


@pytest.mark.parametrize("name", ["penny.yaml", "ellipse_a2.yaml"])
def test_shipped_cases_validate(name):
    from mpi_util import REPO_ROOT
    case = load_case(str(REPO_ROOT / "cases" / name))
    assert case["material"] == {"E": 200.0e9, "nu": 0.25, "rho": 7800.0}
    assert case["contact"] is None


# --- dump / validate round trip ----------------------------------------------------------------

@pytest.mark.parametrize("overrides", [
    {},
    {"material": {"E": 2.0e11, "nu": -0.3, "rho": 1e-5}, "load": {"k2a": 0.0, "tau": 1.2345678901234567e-7},
     "solver": {"symmetry": "full", "kernel": "closed"}, "petsc_options": "-ksp_type gmres -pc_type none",
     "output": {"path": "some dir/x: y.h5"}},
])
def test_dump_validate_round_trip(overrides):
    raw = minimal()
    for sec, val in overrides.items():
        if isinstance(val, dict):
            raw.setdefault(sec, {}).update(val)
        else:
            raw[sec] = val
    case = validate(raw)
    text = dump(case)
    again = validate(yaml.safe_load(text))
    assert again == case
    for sec in ("material", "crack", "load"):
        for k, v in case[sec].items():
            assert abs(again[sec][k] - v) <= FLOAT_ROUND_TRIP_TOL * abs(v)
    # dump keeps the schema's section order
    assert list(yaml.safe_load(text)) == list(SCHEMA)
    assert casemod.dump(again) == text
