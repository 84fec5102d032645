"""Tests of bie_mpi.config.validate: required keys, unknown keys, types and ranges, each a one-line message."""
import math

import pytest

from bie_mpi.config import validate
from raw_case import err, minimal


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
    ("mesh", "interior_ratio", 0.05),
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
