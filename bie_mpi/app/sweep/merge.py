"""Gather a sweep's task files into curves; refuse tasks computed with other settings."""
import os

import numpy as np
import yaml

from ...results import writer
from .spec import SWEPT, SweepError, task_path, tasks


def settings_signature(case_text, core=False):
    """The resolved case without the swept keys (and without `contact` when core): what must agree."""
    case = yaml.safe_load(case_text)
    for key in SWEPT:
        sec, k = key.split(".")
        if isinstance(case.get(sec), dict):
            case[sec].pop(k, None)
    if core:
        case.pop("contact", None)
    return yaml.safe_dump(case, sort_keys=True)


def merge(spec, folder, out):
    """Gather the task files into /curves/a_over_b=X/<label>/{k2a, KII_..., KIII_...}; refuse mixed settings."""
    import h5py
    curves, by_label, core, missing = {}, {}, None, []
    for task_id, _ in tasks(spec):
        path = task_path(spec, folder, task_id)
        if not os.path.exists(path):
            missing.append(task_id)
            continue
        with h5py.File(path, "r") as f:
            for name in f:
                a = f[name]["sif"].attrs
                case = yaml.safe_load(a["case"])
                full, bare = settings_signature(a["case"]), settings_signature(a["case"], core=True)
                if name in by_label and by_label[name][0] != full:
                    _refuse(by_label[name], (full, path))
                if core is not None and core[0] != bare:
                    _refuse(core, (bare, path))
                by_label.setdefault(name, (full, path))
                core = core or (bare, path)
                key = (case["crack"]["b"] / case["crack"]["a"], name)
                curves.setdefault(key, []).append((case["load"]["k2a"], a["KII_max_over_static_beta0"],
                                                   a["KIII_max_over_static_beta90"], task_id, bool(a["converged"])))
    if missing:
        raise SweepError(f"merge: tasks {missing[:10]}{'...' if len(missing) > 10 else ''} have no output yet")
    groups = {}
    for (aspect, name), rows in sorted(curves.items()):
        rows.sort()
        arr = np.array([r[:3] for r in rows], dtype=float)
        groups[f"curves/a_over_b={1 / aspect:g}/{name}"] = (
            {"k2a": arr[:, 0], "KII_over_static_beta0": arr[:, 1], "KIII_over_static_beta90": arr[:, 2],
             "task": np.array([r[3] for r in rows]), "converged": np.array([r[4] for r in rows])},
            {"b_over_a": aspect})
    writer.write(out, {"spec": yaml.safe_dump(spec), "settings": core[0] if core else ""}, groups)
    return out


def _refuse(a, b):
    la, lb = a[0].splitlines(), b[0].splitlines()
    diff = next((x for x, y in zip(la, lb) if x != y), "(length)")
    raise SweepError(f"merge: {b[1]} was computed with other settings than {a[1]} (first difference: {diff.strip()})")
