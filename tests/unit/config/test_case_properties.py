"""Property tests (hypothesis) of the case parser under random malformed input.

Whatever validate / apply_override / load_case are given, they either return a case that passes
validate again unchanged, or raise CaseError whose message is one line (at most MAX_MESSAGE
characters) naming the section or key at fault; never any other exception.
"""
import copy
import math

import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from bie_mpi.config import CONTACT, SCHEMA, CaseError, apply_override, load_case, validate

# Long values are cut to 80 characters in messages; the key, schema text and allowed list add the rest.
MAX_MESSAGE = 600
SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

GOOD = {"material": {"E": 200.0e9, "nu": 0.25, "rho": 7800.0}, "crack": {"a": 1.0, "b": 0.5},
        "load": {"k2a": 1.0}}
NAMES = sorted(set(SCHEMA) | {k for s in SCHEMA.values() if isinstance(s, dict) for k in s} | set(CONTACT))

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=-10 ** 500, max_value=10 ** 500),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=200), st.binary(max_size=20),
    st.sampled_from(["nan", "inf", "-inf", "1e400", "200.0e9", "quarter", "", "\n", "a\nb", "\x00"]),
)
keys = st.one_of(st.sampled_from(NAMES), st.text(max_size=12), st.integers(), st.none(), st.booleans(),
                 st.floats(allow_nan=False))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(keys, inner, max_size=4)), max_leaves=12)


def _named(msg, raw_keys):
    """The message names something: a schema section/key, a given key, 'case', or '--set'."""
    return any(n in msg for n in NAMES) or msg.startswith(("case", "--set")) or any(
        isinstance(k, str) and k and k in msg for k in raw_keys)


def _assert_good_error(exc, raw_keys=()):
    msg = str(exc)
    assert "\n" not in msg and "\r" not in msg, repr(msg)
    assert 0 < len(msg) <= MAX_MESSAGE, len(msg)
    assert _named(msg, raw_keys), msg


def _outcome(fn, *args, raw_keys=()):
    try:
        case = fn(*args)
    except CaseError as exc:
        _assert_good_error(exc, raw_keys)
        return None
    assert validate(copy.deepcopy(case)) == case  # a resolved case is a fixed point
    return case


@SETTINGS
@given(values)
def test_validate_any_value(raw):
    _outcome(validate, raw, raw_keys=list(raw) if isinstance(raw, dict) else [])


@SETTINGS
@given(st.sampled_from(sorted(SCHEMA)), st.dictionaries(keys, values, max_size=4))
def test_validate_random_section(section, body):
    raw = copy.deepcopy(GOOD)
    raw[section] = body
    _outcome(validate, raw, raw_keys=list(body))


@SETTINGS
@given(st.sampled_from([(s, k) for s, spec in SCHEMA.items() if isinstance(spec, dict) for k in spec]
                       + [("contact", k) for k in CONTACT]), values)
def test_validate_one_bad_value(where, value):
    """One key of a good case replaced by anything: a good case or a CaseError naming that key."""
    sec, key = where
    raw = copy.deepcopy(GOOD)
    if sec == "contact":
        raw["contact"] = {"friction": 0.3, "normal_pressure": 1.0}
    raw.setdefault(sec, {})[key] = value
    try:
        case = validate(raw)
    except CaseError as exc:
        _assert_good_error(exc)
        assert f"{sec}.{key}" in str(exc) or (sec, key) in (("crack", "a"), ("crack", "b")) and "crack.b" in str(exc), str(exc)
        return
    v = case[sec][key]
    assert not isinstance(v, float) or math.isfinite(v)


@SETTINGS
@given(st.lists(st.text(max_size=40), max_size=4))
def test_overrides_any_text(items):
    """Random --set strings on a good case."""
    def go(items):
        raw = copy.deepcopy(GOOD)
        for it in items:
            apply_override(raw, it)
        return validate(raw)
    _outcome(go, items)


@SETTINGS
@given(st.lists(st.tuples(st.sampled_from(["material.E", "crack.a", "load.k2a", "mesh.n_front", "contact.friction",
                                           "contact.normal_pressure", "contact", "output.path", "petsc_options",
                                           "solver.symmetry", "materail.E", "mesh.nfront"]),
                          st.text(max_size=30)), max_size=3))
def test_overrides_known_keys_random_values(pairs):
    def go(pairs):
        raw = copy.deepcopy(GOOD)
        for k, v in pairs:
            apply_override(raw, f"{k}={v}")
        return validate(raw)
    _outcome(go, pairs)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode),
                 values.map(lambda v: yaml.safe_dump(v).encode()),
                 st.builds(lambda a, b: (yaml.safe_dump(GOOD) + a).encode() + b, st.text(max_size=60),
                           st.binary(max_size=10))))
def test_load_case_any_file(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("prop") / "case.yaml"
    path.write_bytes(content)
    _outcome(load_case, str(path))
