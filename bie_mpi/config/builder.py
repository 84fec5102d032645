"""One case builder for code and tests, and the quantities every layer derives from a case."""
from .schema import SCHEMA, SEED_MATERIAL
from .validate import validate

# contact.report_every for runs that should not print the loop (benchmarks, tests, sweep tasks).
SILENT = 10 ** 9


def build_case(aspect=1.0, k2a=0.0, friction=None, *, as_contact=False, **sections):
    """The resolved case of a crack a = 1 m, b = aspect, on the seed's material (SEED_MATERIAL), at
    load.k2a = k2a; friction = kτ presses the faces with q_n = 1 Pa and a silent loop (None: no
    contact). Keyword sections (mesh={...}, solver={...}, contact={...}, load={...}, material={...},
    output={...}) are merged over that; validation is the case file's (config.validate)."""
    unknown = set(sections) - set(SCHEMA)
    if unknown:
        raise TypeError(f"build_case: unknown section(s) {sorted(unknown)}")
    raw = {"material": dict(SEED_MATERIAL), "crack": {"a": 1.0, "b": float(aspect)}, "load": {"k2a": float(k2a)},
           "output": {"path": "unused.h5"}}
    if friction is not None:
        raw["contact"] = {"friction": friction, "normal_pressure": 1.0, "report_every": SILENT}
    for sec, value in sections.items():
        if isinstance(value, dict) and isinstance(raw.get(sec), dict):
            raw[sec] = {**raw[sec], **value}
        else:
            raw[sec] = value
    return validate(raw, as_contact=as_contact)


def friction_strength(case):
    """g = kτ q_n / τ of a contact case: the only friction parameter the normalised SIFs depend on."""
    c = case["contact"]
    return c["friction"] * c["normal_pressure"] / case["load"]["tau"]
