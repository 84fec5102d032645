"""Whether a task's file holds what the spec asks now: the recorded cases compared with the resolved ones.

A task file records, per friction value, the resolved case it was computed from (`<label>/sif`
attribute `case`). States: `missing` (no file), `unreadable` (truncated, not HDF5, or without a
group or record of the spec's friction values), `stale` (a recorded case differs from what the spec
resolves now: the first differing dotted key is named; or its error bars were made by an earlier version
of contact.error_estimate: refine, config.ESTIMATE_VERSION), `done`. Only `done` counts as finished.
"""
import os

import yaml

from ...config import ESTIMATE_VERSION
from .spec import FRICTION_KEY, label, spec_case, task_path

DONE, MISSING, STALE, UNREADABLE = "done", "missing", "stale", "unreadable"


def first_difference(want, got, prefix=""):
    """The first dotted key where two nested mappings differ, with both values: 'key: recorded X, the spec asks Y'."""
    if isinstance(want, dict) and isinstance(got, dict):
        for key in list(want) + [k for k in got if k not in want]:
            if key not in got or key not in want or want[key] != got[key]:
                inner = first_difference(want.get(key), got.get(key), f"{prefix}{key}.")
                if inner:
                    return inner
        return None
    if want == got:
        return None
    return f"{prefix[:-1]}: recorded {got!r}, the spec asks {want!r}"


def recorded_case(text):
    """The resolved case a task file records; one recorded before mesh.element existed was computed with
    piecewise constants, which is what an absent key still means (config.schema.ELEMENTS), one recorded
    before contact.error_estimate existed estimated no error (its default, none), and one recorded before
    contact.lift existed lifted no harmonic (its default, 0)."""
    case = yaml.safe_load(text)
    if isinstance(case, dict) and isinstance(case.get("mesh"), dict):
        case["mesh"].setdefault("element", "constant")
    if isinstance(case, dict) and isinstance(case.get("contact"), dict):
        case["contact"].setdefault("error_estimate", "none")
        case["contact"].setdefault("lift", 0)
    return case


def task_state(spec, base, folder, params):
    """(state, detail) of the task with varied values `params` (detail: why, for stale / unreadable)."""
    import h5py
    path = task_path(spec, folder, params)
    if not os.path.exists(path):
        return MISSING, ""
    try:
        with h5py.File(path, "r") as f:
            recorded = {name: (f[f"{name}/sif"].attrs["case"], f[f"{name}/sif"].attrs.get("error_estimate_version", 1))
                        for name in map(label, spec[FRICTION_KEY]) if f"{name}/sif" in f and "case" in f[f"{name}/sif"].attrs}
    except (OSError, KeyError, ValueError) as exc:
        return UNREADABLE, f"{path}: cannot be read ({type(exc).__name__})"
    for friction in spec[FRICTION_KEY]:
        if label(friction) not in recorded:
            return UNREADABLE, f"{path}: no record of {label(friction)}"
        text, version = recorded[label(friction)]
        want = spec_case(spec, base, params, friction)
        diff = first_difference(want, recorded_case(text))
        if diff:
            return STALE, f"{path}: {label(friction)}: {diff}"
        if want["contact"] is not None and want["contact"]["error_estimate"] == "refine" and version != ESTIMATE_VERSION:
            return STALE, (f"{path}: {label(friction)}: error bars made by version {int(version)} of contact.error_estimate: "
                           f"refine, the code's is {ESTIMATE_VERSION}")
    return DONE, ""
