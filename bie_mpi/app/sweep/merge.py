"""Gather a sweep's task files into curves over load.k2a; refuse what is not what the spec asks.

Every task must be `done` (app.sweep.status: its recorded cases are what the spec resolves now), or
merge refuses naming the task, its file and the first differing key. Layout of the merged file:
root attrs `spec` (the spec as read), `base_case` (the resolved case of the first task at its first
friction value: every key, contact included) and `settings` (kept for older readers: the same
without the varied keys); one group per curve `/curves/a_over_b=X[/key=value...]/<label>` with
datasets k2a, KII_over_static_beta0, KIII_over_static_beta90, task, converged and attrs b_over_a,
`case` (the curve's first task's resolved case) and `differs` (YAML: the dotted keys where that case
differs from base_case, other than load.k2a). A varied key other than load.k2a, crack.a, crack.b with
more than one value adds a `key=value` level to the curve's path. The writer labels each curve
(results.layout): k2a is the dimension scale of the curve's datasets (units "1", like the ratios), so
`xarray.open_dataset(out, group="curves/a_over_b=1/k_tau=0.3", engine="h5netcdf")` indexes them by k2a.
"""
import os

import numpy as np
import yaml

from ... import config
from ...results import writer
from .spec import FRICTION_KEY, SweepError, label, spec_case, task_path, tasks, values
from .status import DONE, MISSING, task_state

# Varied keys that are the curve's abscissa or its shape (its a/b level), not a level of their own.
AXES = ("load.k2a", "crack.a", "crack.b")


def _flat(case, prefix=""):
    out = {}
    for k, v in case.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _levels(spec):
    """The varied keys that make curve levels: not an axis, more than one value."""
    return [k for k, v in spec["vary"].items() if k not in AXES and len(values(k, v)) > 1]


def _refuse_unfinished(spec, base, folder, todo):
    problems = []
    for task_id, params in todo:
        state, why = task_state(spec, base, folder, params)
        if state != DONE:
            problems.append((task_id, state, why))
    missing = [t for t, s, _ in problems if s == MISSING]
    other = [(t, s, w) for t, s, w in problems if s != MISSING]
    if other:
        t, s, why = other[0]
        more = f" (and {len(other) - 1} more)" if len(other) > 1 else ""
        raise SweepError(f"merge: task {t} is {s}{more}: {why}; `sweep run` recomputes it")
    if missing:
        raise SweepError(f"merge: tasks {missing[:10]}{'...' if len(missing) > 10 else ''} have no output yet")


def _check_out(spec, folder, out, overwrite):
    out_abs = os.path.abspath(out)
    tasks_dir = os.path.abspath(os.path.join(folder, spec["output"]))
    if os.path.commonpath([out_abs, tasks_dir]) == tasks_dir:
        raise SweepError(f"merge: {out}: inside the task folder {tasks_dir}; write the merged file elsewhere")
    if os.path.exists(out) and not overwrite:
        raise SweepError(f"merge: {out}: exists; pass --overwrite to replace it")


def merge(spec, base, folder, out, overwrite=False):
    """Write the curves of a finished sweep to `out` (layout in the module docstring); SweepError otherwise."""
    import h5py
    _check_out(spec, folder, out, overwrite)
    todo = tasks(spec)
    _refuse_unfinished(spec, base, folder, todo)
    levels = _levels(spec)
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    base_case = spec_case(spec, base, todo[0][1], first) if todo else None
    curves = {}
    for task_id, params in todo:
        with h5py.File(task_path(spec, folder, params), "r") as f:
            for friction in spec[FRICTION_KEY]:
                name = label(friction)
                a = f[f"{name}/sif"].attrs
                case = spec_case(spec, base, params, friction)
                path = f"curves/a_over_b={case['crack']['a'] / case['crack']['b']:g}/" + "".join(
                    f"{k}={params[k]}/" for k in levels) + name
                curve = curves.setdefault(path, {"case": case, "rows": []})
                errors = tuple(float(a.get(f"{n}_error", np.nan)) for n in ("KII_max_over_static_beta0",
                                                                             "KIII_max_over_static_beta90"))
                curve["rows"].append((case["load"]["k2a"], a["KII_max_over_static_beta0"],
                                      a["KIII_max_over_static_beta90"], task_id, bool(a["converged"])) + errors)
    groups = {path: _curve_group(c, base_case) for path, c in sorted(curves.items())}
    settings = _flat(base_case) if base_case else {}
    for key in list(spec["vary"]) + ["contact.friction"]:
        settings.pop(key, None)
    writer.write(out, {"spec": yaml.safe_dump(spec), "base_case": config.dump(base_case) if base_case else "",
                       "settings": yaml.safe_dump(settings, sort_keys=True)}, groups)
    return out


def _curve_group(curve, base_case):
    rows = sorted(curve["rows"])
    arr = np.array([r[:3] for r in rows], dtype=float)
    case = curve["case"]
    base, mine = _flat(base_case), _flat(case)
    differs = {k: mine.get(k) for k in sorted(set(base) | set(mine)) if k != "load.k2a" and base.get(k) != mine.get(k)}
    data = {"k2a": arr[:, 0], "KII_over_static_beta0": arr[:, 1], "KIII_over_static_beta90": arr[:, 2],
            "task": np.array([r[3] for r in rows]), "converged": np.array([r[4] for r in rows])}
    errors = np.array([r[5:7] for r in rows], dtype=float)
    if np.isfinite(errors).any():           # estimated (contact.error_estimate: refine): NaN where not
        data.update(KII_over_static_beta0_error=errors[:, 0], KIII_over_static_beta90_error=errors[:, 1])
    return (data,
            {"b_over_a": case["crack"]["b"] / case["crack"]["a"], "case": config.dump(case),
             "differs": yaml.safe_dump(differs, sort_keys=True)})
