"""Tests of bie_mpi.config: --set overrides, YAML loading of case files, dump / validate round trip."""
import pytest
import yaml

from bie_mpi import config as casemod
from bie_mpi.config import CaseError, SCHEMA, apply_override, dump, load_case, validate
from mpi_util import REPO_ROOT
from raw_case import err, minimal

# Exact-equality round trips need no tolerance; floats compared after a YAML round trip use this
# (repr-based float dumping in PyYAML is exact, so any nonzero error would be a real loss).
FLOAT_ROUND_TRIP_TOL = 0.0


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
