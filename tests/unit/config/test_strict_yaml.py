"""bie_mpi.config.strict_yaml (issue 17, "No silent wrong results"): what a case file or a sweep spec says
is what runs. Duplicate keys at any depth, anchors, aliases and merge keys are refused in one line
naming the key and its lines; scalars resolve by the YAML 1.2 core schema (07700 is 7700, 1:04 and
yes are text); a file over MAX_BYTES is refused before it is read; `--set` values are read the same way;
dimensional inputs outside [SI_MIN, SI_MAX] are refused naming the range."""
import time
import tracemalloc

import pytest
import yaml

from bie_mpi.config import CaseError, apply_override, load_case, validate
from bie_mpi.config import strict_yaml
from bie_mpi.config.schema import SI_MAX, SI_MIN
from mpi_util import REPO_ROOT
from raw_case import minimal

# The alias bomb below is 9 levels of 9 aliases: PyYAML shares the aliased lists, but whatever walks
# the value (validation, the dump into every output file) meets 9^9 = 387 420 489 strings (a 648-byte
# bomb ran > 110 s in 1.5 GB: docs/performance.md, "Strict YAML"). Refused at its first anchor it
# takes well under a second and a few MB (measured: ~1 ms, ~0.01 MB).
BOMB_SECONDS = 1.0
BOMB_PEAK_BYTES = 8 * 2 ** 20


def bomb(levels=9):
    """The "billion laughs" document: level i is a list of 9 aliases of level i - 1."""
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def refused(text):
    """The one-line message strict_yaml.loads(text) refuses with."""
    with pytest.raises(strict_yaml.StrictYAMLError) as info:
        strict_yaml.loads(text)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# --- duplicate keys ---------------------------------------------------------------------------------

def test_duplicate_key_at_top_level_names_it_and_both_lines():
    text = "material: {E: 1.0}\ncrack: {a: 1.0}\nload: {k2a: 1.0}\ncrack: {a: 2.0}\n"
    assert yaml.safe_load(text)["crack"] == {"a": 2.0}          # PyYAML: the later one, silently
    assert refused(text) == "key 'crack' appears twice, at lines 2 and 4 (which one is meant?)"


def test_duplicate_key_nested_block_and_flow():
    block = "material:\n  E: 200.0e9\n  nu: 0.25\n  E: 100.0e9\n"
    assert refused(block) == "key 'E' appears twice, at lines 2 and 4 (which one is meant?)"
    flow = "x: 1\nmesh: {n_front: 64, band_rings: 2, n_front: 96}\n"
    assert refused(flow) == "key 'n_front' appears twice, at lines 2 and 2 (which one is meant?)"
    deep = "vary:\n  load.k2a: [0.0]\n  crack.b:\n    - 1.0\n  load.k2a: [1.0]\n"
    assert refused(deep) == "key 'load.k2a' appears twice, at lines 2 and 5 (which one is meant?)"


def test_equal_keys_of_other_spelling_are_duplicates_too():
    # 1 and 0x1 are the same int key; a long key is cut in the message
    assert "appears twice, at lines 1 and 2" in refused("1: a\n0x1: b\n")
    long = "k" * 100
    msg = refused(f"{long}: 1\n{long}: 2\n")
    assert "..." in msg and len(msg) < 140


def test_duplicate_in_a_case_file_names_the_file(tmp_path):
    p = tmp_path / "dup.yaml"
    p.write_text(yaml.safe_dump(minimal()) + "load: {k2a: 2.0}\n")
    with pytest.raises(CaseError) as info:
        load_case(str(p))
    assert str(info.value).startswith(f"case file {str(p)!r}: key 'load' appears twice, at lines ")


# --- anchors, aliases, merge keys, the alias bomb ---------------------------------------------------

@pytest.mark.parametrize("text, line", [
    ("material: &m {E: 1.0}\ncrack: *m\n", 1),
    ("a: 1\nb: &x 2\n", 2),
    ("base: {E: 1.0}\nmaterial:\n  <<: {E: 2.0}\n  nu: 0.25\n", 3),
])
def test_anchors_aliases_and_merge_keys_refused(text, line):
    msg = refused(text)
    assert f"line {line}" in msg and "not supported" in msg
    assert ("anchor or alias" in msg) or ("merge key '<<'" in msg), msg


def test_alias_bomb_refused_fast_in_bounded_memory():
    text = bomb()
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        msg = refused(text)
        took = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert msg == "anchor or alias at line 1: not supported (write the value out)"
    assert took < BOMB_SECONDS, took
    assert peak < BOMB_PEAK_BYTES, peak


# --- YAML 1.2 core scalars --------------------------------------------------------------------------

@pytest.mark.parametrize("text, value", [
    ("07700", 7700),            # YAML 1.1 (PyYAML): octal 4032
    ("0o17", 15), ("0x1F", 31), ("-12", -12), ("+3", 3),
    ("1:04", "1:04"),           # YAML 1.1: sexagesimal 64
    ("yes", "yes"), ("no", "no"), ("on", "on"), ("off", "off"), ("y", "y"),   # YAML 1.1: booleans
    ("true", True), ("False", False),
    ("200.0e9", 200.0e9),       # YAML 1.1 (PyYAML): the string '200.0e9'
    ("1e3", 1000.0), (".5", 0.5), ("7.", 7.0), ("-1.5E-3", -1.5e-3),
    ("1_000", "1_000"),         # YAML 1.1: 1000
    ("0b101", "0b101"),         # YAML 1.1: 5
    ("~", None), ("null", None), ("", None),
    ("2001-12-14", "2001-12-14"),  # YAML 1.1: a date
])
def test_core_schema_scalars(text, value):
    got = strict_yaml.loads(f"v: {text}\n")["v"]
    assert got == value and type(got) is type(value), (text, got)


def test_special_floats():
    got = strict_yaml.loads("a: .inf\nb: -.Inf\nc: .NaN\n")
    assert got["a"] == float("inf") and got["b"] == float("-inf") and got["c"] != got["c"]


def test_yaml12_in_a_case_file(tmp_path):
    """07700 is the density 7700 (not 4032); 1:04 as k2a and yes as the symmetry are refused by validation."""
    raw = minimal()
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(raw).replace("7800.0", "07700"))
    case = load_case(str(p))
    assert case["material"]["rho"] == 7700.0
    p.write_text(yaml.safe_dump(raw).replace("k2a: 1.0", "k2a: 1:04"))
    with pytest.raises(CaseError, match=r"^load\.k2a = '1:04': must be float"):
        load_case(str(p))
    p.write_text(yaml.safe_dump(raw) + "solver: {symmetry: yes}\n")
    with pytest.raises(CaseError, match=r"^solver\.symmetry = 'yes': must be quarter \| full"):
        load_case(str(p))


def test_set_values_read_the_same_way():
    raw = apply_override(minimal(), "material.rho=07700")
    assert raw["material"]["rho"] == 7700
    assert apply_override(minimal(), "load.k2a=1:04")["load"]["k2a"] == "1:04"
    assert apply_override(minimal(), "solver.symmetry=yes")["solver"]["symmetry"] == "yes"
    for item, fragment in (("mesh.n_front=&a 64", "anchor or alias"),
                           ("solver={near_factor: 3.0, near_factor: 2.0}", "key 'near_factor' appears twice")):
        with pytest.raises(CaseError) as info:
            apply_override(minimal(), item)
        assert fragment in str(info.value) and "not valid YAML" in str(info.value), str(info.value)


# --- size ------------------------------------------------------------------------------------------

def test_file_over_max_bytes_refused_without_reading(tmp_path, monkeypatch):
    p = tmp_path / "big.yaml"
    with open(p, "wb") as fh:                  # 32 MB comment-only: sparse, made at once
        fh.truncate(32 * 2 ** 20)
    opened = []
    monkeypatch.setattr(strict_yaml, "open", lambda *a, **k: opened.append(a) or 1 / 0, raising=False)
    with pytest.raises(strict_yaml.StrictYAMLError, match=r"^larger than 256 kB: not a case file$"):
        strict_yaml.load_file(str(p))
    assert not opened
    monkeypatch.undo()
    p.write_text("# x\n" * (strict_yaml.MAX_BYTES // 4) + "a: 1\n")    # just over: refused
    with pytest.raises(strict_yaml.StrictYAMLError, match="larger than"):
        strict_yaml.load_file(str(p))
    p.write_text("# x\n" * (strict_yaml.MAX_BYTES // 4 - 2) + "a: 1\n")   # just under: read
    assert strict_yaml.load_file(str(p)) == {"a": 1}
    assert "larger than" in refused(" " * (strict_yaml.MAX_BYTES + 1))


def test_deep_nesting_is_one_line():
    assert refused("[" * 50_000 + "]" * 50_000) == "nested too deeply"


# --- magnitudes ------------------------------------------------------------------------------------

@pytest.mark.parametrize("section, key, value", [
    ("material", "E", 1e-320), ("material", "E", 1e31), ("material", "rho", 1e-320), ("material", "rho", 1e300),
    ("crack", "a", 1e200), ("crack", "b", 1e-40), ("load", "tau", 1e308), ("load", "tau", 5e-324),
])
def test_magnitudes_outside_the_si_range_refused(section, key, value):
    raw = minimal()
    if key == "a":
        raw["crack"]["b"] = 1.0
    raw.setdefault(section, {})[key] = value
    with pytest.raises(CaseError) as info:
        validate(raw)
    msg = str(info.value)
    assert msg.startswith(f"{section}.{key} = {value!r}: must be ") and "in [1e-30, 1e+30]" in msg, msg


def test_normal_pressure_range_and_the_bounds_themselves():
    raw = minimal()
    raw["contact"] = {"friction": 0.3, "normal_pressure": 1e308}
    with pytest.raises(CaseError, match=r"contact\.normal_pressure = 1e\+308: .*in \[1e-30, 1e\+30\]"):
        validate(raw)
    raw = minimal()
    raw["material"].update(E=SI_MAX, rho=SI_MIN)
    raw["crack"].update(a=SI_MAX, b=SI_MIN)
    raw["load"]["tau"] = SI_MAX
    case = validate(raw)
    assert case["material"]["E"] == SI_MAX and case["crack"]["b"] == SI_MIN


def _numbers(value):
    """PyYAML's strings that are YAML 1.2 floats (200.0e9) as floats, recursively."""
    if isinstance(value, dict):
        return {k: _numbers(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_numbers(v) for v in value]
    if isinstance(value, str):
        try:
            return float(value) if value[:1] in "0123456789+-." else value
        except ValueError:
            return value
    return value


@pytest.mark.parametrize("path", sorted(str(p.relative_to(REPO_ROOT)) for p in
                                        [*(REPO_ROOT / "cases").glob("*.yaml"), *(REPO_ROOT / "jobs").glob("*.yaml")]))
def test_shipped_files_read_alike(path):
    """The shipped cases and sweep specs mean under the strict reader what PyYAML read (up to the
    exponents without a sign, which PyYAML kept as text and validation turned into floats)."""
    strict, pyyaml = strict_yaml.load_file(str(REPO_ROOT / path)), yaml.safe_load((REPO_ROOT / path).read_text())
    assert strict == _numbers(pyyaml)
